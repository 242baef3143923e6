# Weights & Biases: offline automatically when no credentials are found (sync later with
# `wandb sync outputs/runs/.../wandb/offline-run-*`). Runs are grouped by system, tagged with the
# dataset, the seed, `protocol=NAME` (mulvprl-paper) and `mirrored` where set; one job type per
# stage; the run id is kept in the stage folder so that a resumed run continues the same W&B run.
wandb:
  _target_: lightning.pytorch.loggers.WandbLogger
  _partial_: true
  project: mulvprl
  entity: null
  offline: null   # null: offline unless credentials are found; true/false to force
  log_model: false
