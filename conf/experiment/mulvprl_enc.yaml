# @package _global_
# MulVPRL_Enc (Table 3): MulVPRL's encoder, projectors and heads on the present frame only (no
# GRU), trained in one stage with MulSL (MSE + β·BCE).
defaults:
  - /hparams/mulvprl_one_stage@hparams
  - /encoder/resnet8@backbone.encoder
  - /temporal/last@backbone.temporal
  - /stage/supervised@stages.train

hp: ${hparams.${data.name}}

data:
  history: 0
  step: 1
  future: false

backbone:
  _target_: mulvprl.models.ProspectiveBackbone
  projectors:
    steer: {_target_: mulvprl.models.KerasLinear, in_features: 128, out_features: 128}
    coll: {_target_: mulvprl.models.KerasLinear, in_features: 128, out_features: 128}

stages:
  train:
    module:
      heads: {_target_: mulvprl.models.TaskHeads, in_dim: 128, tasks: [steer, coll]}
