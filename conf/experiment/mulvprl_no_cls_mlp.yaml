# @package _global_
# MulVPRL_noClsMLP (Table 3): MulVPRL without ClsMLP. Stage I SupCR + β·SupCon (both projectors),
# stage II MSE on the steering head only.
defaults:
  - mulvprl

stages:
  head:
    module:
      heads: {tasks: [steer]}
