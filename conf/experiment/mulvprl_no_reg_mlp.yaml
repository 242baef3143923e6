# @package _global_
# MulVPRL_noRegMLP (Table 3): MulVPRL without RegMLP. Stage I SupCR + β·SupCon (both projectors),
# stage II BCE on the collision head only.
defaults:
  - mulvprl

stages:
  head:
    module:
      heads: {tasks: [coll]}
