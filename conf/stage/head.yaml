# MulVPRL stage II (SPEC §2): Linear(128, 1) heads on the frozen backbone's L2-normalised
# projections, MSE + β·BCE. Needs init_from: the stage-I stage.
init_from: contrastive
module:
  _target_: mulvprl.lightning_modules.SupervisedStage
  backbone: ${backbone}
  heads: {_target_: mulvprl.models.TaskHeads, in_dim: 128, tasks: [steer, coll]}
  freeze_backbone: true
  cache_features: true  # frozen features computed once per sample (first epoch), then reused
  loss: {_target_: mulvprl.losses.MulSLLoss, beta: "${hp.beta}"}
  l2: 0.0
  optimizer: {_target_: torch.optim.Adam, _partial_: true, lr: "${hp.head.lr}"}
  lr_decay: ${hp.head.lr_decay}
monitor: val/loss
trainer:
  max_epochs: ${hp.head.epochs}
