# @package _global_
# 3D LSTM+SL (Du et al. 2019): 3×3×3 convolutions over the frame sequence, then a 2-layer LSTM,
# one stage MSE, steering only. MulVPRL's window (4 frames, step 2).
defaults:
  - /hparams/sl_baselines@hparams
  - /stage/supervised@stages.train

hp: ${hparams.${data.name}}

data:
  history: 3
  step: 2
  future: false

backbone:
  _target_: torch.nn.Sequential
  _args_:
    - {_target_: mulvprl.models.Conv3DStack, in_channels: 1, channels: [16, 32, 64]}
    - {_target_: mulvprl.models.LSTMTemporal, input_dim: 64, hidden_dim: 128, num_layers: 2}

stages:
  train:
    module:
      heads: {_target_: mulvprl.models.TaskHeads, in_dim: 128, tasks: [steer]}
