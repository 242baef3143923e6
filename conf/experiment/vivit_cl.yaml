# @package _global_
# ViViT+CL (Zheng et al. 2022): a small factorised video ViT over 4 frames; stage I contrast of two
# augmented views weighted by the "positiveness" (cosine) of the sequences' label vectors, stage II
# a linear steering probe on the frozen features.
defaults:
  - /hparams/vivit@hparams
  - /stage/two_view@stages.contrastive
  - /stage/probe@stages.head

hp: ${hparams.${data.name}}

data:
  history: 3
  step: 2
  future: false

backbone:
  _target_: mulvprl.models.ContrastiveEncoder
  sequence_encoder:
    _target_: mulvprl.models.FactorisedViViT
    input_size: ${input_size:${data}}
    num_frames: 4  # at least data.history + 1
    patch_size: 16
    dim: 64
    spatial_depth: 2
    temporal_depth: 2
    num_heads: 4
    mlp_dim: 128
    dropout: 0.0
    pool: mean  # see FactorisedViViT
  projectors:
    steer: {_target_: mulvprl.models.KerasLinear, in_features: 64, out_features: 64}

stages:
  contrastive:
    module:
      loss: {_target_: mulvprl.losses.PositivenessLoss}
