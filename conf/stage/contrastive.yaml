# MulVPRL stage I (SPEC §2): SupCR on steering + β·SupCon on collision, prospective → future.
module:
  _target_: mulvprl.lightning_modules.ProspectiveStage
  backbone: ${backbone}
  loss:
    _target_: mulvprl.losses.ProspectiveContrastiveLoss
    temperature: ${hp.temperature}
    beta: ${hp.beta}
    normalise_by_batch: true
  l2: 1.0e-4
  optimizer: {_target_: torch.optim.Adam, _partial_: true, lr: "${hp.contrastive.lr}"}
  lr_decay: ${hp.contrastive.lr_decay}
monitor: val/loss
trainer:
  max_epochs: ${hp.contrastive.epochs}
