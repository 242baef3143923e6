# @package _global_
# DroNet+SL (Loquercio et al. 2018): ResNet8 with DroNet's tail (ReLU, Dropout) and two Linear(·, 1)
# heads on the present frame; one stage MSE + β·BCE with DroNet's hard mining (hparams/dronet)
# and augmentation.
defaults:
  - /hparams/dronet@hparams
  - /encoder/dronet@backbone.encoder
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
      # A partial: sized from the backbone's flattened features (6272 at 200×200).
      heads: {_target_: mulvprl.models.TaskHeads, _partial_: true, tasks: [steer, coll]}
      # DroNet's cnn.py: ImageDataGenerator(rotation_range=0.2, width_shift_range=0.2,
      # height_shift_range=0.2), training batches only.
      augment: {_target_: mulvprl.models.ViewAugment, shift: 0.2, rotation: 0.2, brightness: 0.0, contrast: 0.0}
