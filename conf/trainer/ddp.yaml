# Data-parallel training on every visible GPU. data.batch_size is per process; the contrastive
# losses gather embeddings across processes, so the loss sees the global batch.
defaults:
  - default
accelerator: gpu
devices: -1
strategy: ddp
sync_batchnorm: true
