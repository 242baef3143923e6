# One-stage supervised training (MulSL): backbone and heads end to end, MSE + β·BCE over each
# task's samples, with the β schedule and hard mining of the system's hyperparameters (`hp.beta`,
# `hp.hard_mining`; null for none). Systems set `module.heads`.
module:
  _target_: mulvprl.lightning_modules.SupervisedStage
  backbone: ${backbone}
  heads: ???
  freeze_backbone: false
  loss: {_target_: mulvprl.losses.MulSLLoss, beta: "${hp.beta}", hard_mining: "${hp.hard_mining}"}
  l2: ${hp.l2}
  optimizer: {_target_: torch.optim.Adam, _partial_: true, lr: "${hp.train.lr}"}
  lr_decay: ${hp.train.lr_decay}
monitor: val/loss
trainer:
  max_epochs: ${hp.train.epochs}
