# @package _global_
# The paper protocol on real data (data=hdin or data=dronet with data.root=...): Table 1's epochs
# per system and stage (conf/hparams), no mirroring (Tables 2-4; the Table 6 runs add
# data.mirror_train=true). mulvprl-paper runs it; add launcher=slurm on a cluster.
defaults:
  - override /logger: many  # CSV, TensorBoard and W&B (tagged protocol=...; offline without credentials)

protocol: paper
data:
  mirror_train: false
