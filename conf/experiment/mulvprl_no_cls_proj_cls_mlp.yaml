# @package _global_
# MulVPRL_noClsProjClsMLP (Table 3): MulVPRL without ClsProj and ClsMLP. Stage I SupCR only,
# stage II MSE on the steering head: a steering-only system.
defaults:
  - mulvprl

backbone:
  projectors:
    coll: null
stages:
  head:
    module:
      heads: {tasks: [steer]}
