# @package _global_
# A real multi-epoch run (every stage) on small, low-resolution simulator data: about a minute on
# a laptop CPU for MulVPRL; DeepExplorer's ResNet18 + LSTM over 10 frames takes about 4 min on 2
# cores. Good for checking that a change still learns: each stage's last line says whether it beat
# the trivial references (the training mean, the majority class).
defaults:
  - override /data: sim
trainer:
  max_epochs: 3
  limit_train_batches: 30
  log_every_n_steps: 5
data:
  width: 64
  height: 48
  batch_size: 32
  num_workers: 0
  simulate:
    scale: small
