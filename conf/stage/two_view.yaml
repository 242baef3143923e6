# Stage I of a steering-only contrastive baseline: two augmented views of each steering sequence,
# contrasted by the system's view loss (module.loss._target_, set by the experiment).
module:
  _target_: mulvprl.lightning_modules.TwoViewStage
  backbone: ${backbone}
  augment: {_target_: mulvprl.models.ViewAugment, shift: 0.1, rotation: 5.0, brightness: 0.2, contrast: 0.2}
  loss:
    _target_: ???
    temperature: ${hp.temperature}
  l2: ${hp.l2}
  optimizer: {_target_: torch.optim.Adam, _partial_: true, lr: "${hp.contrastive.lr}"}
  lr_decay: ${hp.contrastive.lr_decay}
monitor: val/loss
trainer:
  max_epochs: ${hp.contrastive.epochs}
