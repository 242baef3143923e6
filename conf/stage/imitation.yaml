# DeepExplorer's supervised imitation learning, one stage: MSE(steering) + λ·MSE(z'_{t+1}, z_{t+1}).
module:
  _target_: mulvprl.lightning_modules.ImitationStage
  network: ${backbone}
  loss:
    _target_: mulvprl.losses.DeepExplorerLoss
    feature_weight: ${hp.feature_weight}
    detach_target: true
  l2: ${hp.l2}
  optimizer: {_target_: torch.optim.Adam, _partial_: true, lr: "${hp.train.lr}", amsgrad: true}
  scheduler: {_target_: torch.optim.lr_scheduler.StepLR, _partial_: true, step_size: "${hp.train.step_size}", gamma: "${hp.train.gamma}"}
monitor: val/loss
trainer:
  max_epochs: ${hp.train.epochs}
