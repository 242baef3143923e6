# @package _global_
# MulVPRL (paper §4): stage I prospective contrastive learning (SupCR + β·SupCon) of encoder + GRU +
# projectors; stage II linear heads on the frozen, L2-normalised projections (MSE + β·BCE).
# The base of the two-stage ablations (mulvprl_no_*).
defaults:
  - /hparams/mulvprl@hparams
  - /backbone/prospective@backbone
  - /stage/contrastive@stages.contrastive
  - /stage/head@stages.head

hp: ${hparams.${data.name}}

data:
  history: 3
  step: 2
  future: true
