# DeepExplorer's supervised imitation learning, one stage: its four loss terms (steering from every
# observed pair and from [z_t ⊕ z'_{t+n}], the predicted embeddings of the observed frames and of
# the future one), weight 1 each, with its optimiser (hparams/deepexplorer.yaml).
module:
  _target_: mulvprl.lightning_modules.ImitationStage
  backbone: ${backbone}
  loss: {_target_: mulvprl.losses.DeepExplorerLoss}
  l2: ${hp.l2}
  optimizer: {_target_: torch.optim.Adam, _partial_: true, lr: "${hp.train.lr}", amsgrad: true}
  scheduler: {_target_: torch.optim.lr_scheduler.StepLR, _partial_: true, step_size: "${hp.train.step_size}", gamma: "${hp.train.gamma}"}
monitor: val/loss
trainer:
  max_epochs: ${hp.train.epochs}
