# Stage II of a steering-only contrastive baseline: a linear steering head (MSE) on the frozen
# backbone's features (`state`, projections discarded). Needs init_from: the stage-I stage.
init_from: contrastive
module:
  _target_: mulvprl.lightning_modules.SupervisedStage
  backbone: ${backbone}
  heads: {_target_: mulvprl.models.TaskHeads, _partial_: true, tasks: [steer]}
  head_input: state
  freeze_backbone: true
  cache_features: true  # frozen features computed once per sample (first epoch), then reused
  loss: {_target_: mulvprl.losses.MulSLLoss}  # steering only: no β
  l2: 0.0
  optimizer: {_target_: torch.optim.Adam, _partial_: true, lr: "${hp.head.lr}"}
  lr_decay: ${hp.head.lr_decay}
monitor: val/loss
trainer:
  max_epochs: ${hp.head.epochs}
