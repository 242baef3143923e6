# @package _global_
# Nvidia CNN+SL (PilotNet, Bojarski et al. 2016): 5 convolutions + FC 100-50-10-1 on the present
# frame, one stage MSE, steering only.
defaults:
  - /hparams/sl_baselines@hparams
  - /encoder/pilotnet@backbone.encoder
  - /temporal/last@backbone.temporal
  - /stage/supervised@stages.train

hp: ${hparams.${data.name}}

data:
  history: 0
  step: 1
  future: false

backbone:
  _target_: mulvprl.models.FrameSequenceEncoder

stages:
  train:
    module:
      heads: {_target_: mulvprl.models.TaskHeads, in_dim: 10, tasks: [steer]}
