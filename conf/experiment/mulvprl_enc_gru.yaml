# @package _global_
# MulVPRL_EncwithGRU (Table 3): MulVPRL's encoder, GRU, projectors and heads on 4 frames, trained
# in one stage with MulSL (MSE + β·BCE); no future frame, no contrastive stage.
defaults:
  - /hparams/mulvprl_one_stage@hparams
  - /backbone/prospective@backbone
  - /stage/supervised@stages.train

hp: ${hparams.${data.name}}

data:
  history: 3
  step: 2
  future: false

stages:
  train:
    module:
      heads: {_target_: mulvprl.models.TaskHeads, in_dim: 128, tasks: [steer, coll]}
