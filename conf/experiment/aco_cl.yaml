# @package _global_
# ACO+CL (Zhang et al. 2022): ResNet34 on the present frame with an instance and an action MLP
# head; stage I instance contrast + action-conditioned contrast (|Δsteer| < ε) between two
# augmented views, stage II a linear steering probe on the frozen 512-d features.
defaults:
  - /hparams/aco@hparams
  - /encoder/resnet34@backbone.sequence_encoder.encoder
  - /temporal/last@backbone.sequence_encoder.temporal
  - /stage/two_view@stages.contrastive
  - /stage/probe@stages.head

hp: ${hparams.${data.name}}

data:
  history: 0
  step: 1
  future: false

backbone:
  _target_: mulvprl.models.ContrastiveEncoder
  sequence_encoder:
    _target_: mulvprl.models.FrameSequenceEncoder
  projectors:
    # MoCo v2's projection MLP, one per head.
    instance: &mlp
      _target_: torch.nn.Sequential
      _args_:
        - {_target_: torch.nn.Linear, in_features: 512, out_features: 512}
        - {_target_: torch.nn.ReLU}
        - {_target_: torch.nn.Linear, in_features: 512, out_features: 128}
    action: *mlp

stages:
  contrastive:
    module:
      loss: {_target_: mulvprl.losses.ACOLoss, epsilon: "${hp.epsilon}", action_weight: 1.0}
