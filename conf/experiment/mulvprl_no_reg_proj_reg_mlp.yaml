# @package _global_
# MulVPRL_noRegProjRegMLP (Table 3): MulVPRL without RegProj and RegMLP. Stage I SupCon only,
# stage II BCE on the collision head: a collision-only system.
defaults:
  - mulvprl

backbone:
  projectors:
    steer: null
stages:
  head:
    module:
      heads: {tasks: [coll]}
