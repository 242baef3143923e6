# Each entry is completed by the app with the stage's folder (save_dir) and name.
csv:
  _target_: mulvprl.training.loggers.HistoryCSVLogger
  _partial_: true
