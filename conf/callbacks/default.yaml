# Completed per stage by the app (dirpath, monitor). The best checkpoint is the one tested; it is
# also <stage>/best.ckpt (the same file), the name to give mulvprl-eval, -fly and -export.
best_checkpoint:
  _target_: mulvprl.lightning_modules.BestCheckpoint
  _partial_: true
  filename: "best-{epoch:03d}"
  save_top_k: 1
  save_last: false
  auto_insert_metric_name: false
# last.ckpt every N training steps and every epoch, so a crash loses at most N steps.
last_checkpoint:
  _target_: mulvprl.lightning_modules.LastCheckpoint
  _partial_: true
  every_n_train_steps: 50
# Named after the stage by the app ("contrastive · epoch 3/3").
progress_bar:
  _target_: mulvprl.training.console.StageProgressBar
  _partial_: true
learning_rate:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: step
