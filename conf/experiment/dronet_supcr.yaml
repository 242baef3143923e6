# @package _global_
# DroNet+SupCR (Chang et al. 2023b): ResNet8 (128-d tail) on the present frame; stage I SupCR
# (Rank-N-Contrast) between two augmented views, stage II a linear steering probe on the frozen
# 128-d features.
defaults:
  - /hparams/supcr@hparams
  - /encoder/resnet8@backbone.sequence_encoder.encoder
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
    # Rank-N-Contrast contrasts the encoder's features themselves.
    steer: {_target_: torch.nn.Identity}

stages:
  contrastive:
    module:
      loss: {_target_: mulvprl.losses.SupCRViewLoss}
