# Completed per stage by the app (dirpath, monitor). <stage>/best.ckpt: the best checkpoint by the
# stage's monitor, the one tested and the name to give mulvprl-eval, -fly and -export; one file,
# replaced at each new best (save_top_k: 1; the quickstart's: 11 MB for contrastive, 3.4 MB for head).
best_checkpoint:
  _target_: mulvprl.lightning_modules.BestCheckpoint
  _partial_: true
  save_top_k: 1
  save_last: false
# <stage>/last.ckpt every N training steps and every epoch, so a crash loses at most N steps; what a
# rerun resumes from. As large as best.ckpt: both hold the weights and the optimiser's state.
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
