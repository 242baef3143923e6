# @package _global_
# The paper's Table 6: trained on HDIN with a horizontally mirrored copy of every training
# trajectory (SPEC §2; Tables 2–5 train without it, the data configs' default).
#   mulvprl-train experiment=mulvprl preset=table6 data.root=/data/HDIN
defaults:
  - override /data: hdin
data:
  mirror_train: true
