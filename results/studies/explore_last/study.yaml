# Issue #26, part 5 (every seed flies): MulVPRL-Explore with stage I's last epoch (N_last) against
# MulVPRL-Explore as declared (N), at the confirmation's training seeds 0-9, development suite.
#   mulvprl-study conf/study/explore_last.yaml
# Why: N's training seed 3 flies badly (suite success 0.50; its collision head calls 16 % of the
# long free test views a collision), and the cause measured on it is stage I's checkpoint
# selection: val/loss on the 3 validation worlds kept epoch 1 of 4, and a head trained on stage
# I's last epoch calls none of them a collision (explore_confirm.md). Declared on 2026-12-22,
# before N_last's runs, as a screen: exploratory, no confirmatory comparison, because the seed
# that suggested the lever is among these seeds; it is confirmed, or not, at fresh seeds on the
# sealed suite. N and A are the confirmation's results (reuse: the same overrides, suite and
# flight seeds), so only N_last is trained here. The comparison is Welch's t although N and
# N_last share stage I's training (the same run, another epoch kept): conservative.
# experiment=mulvprl_explore in this file is the one of before 2026-12-25, whose stage I kept
# its epoch of least val/loss: that is what arm N trained. Since explore_last_seal, it keeps the
# last epoch, so a new seed of N would be another training; mulvprl-study refuses to train one.
name: explore_last
suite: development
flight_seeds: [0]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
reference: N
metric: success
confirmatory: []
arms:
  N:
    about: "MulVPRL-Explore as declared: stage I keeps its epoch of least val/loss."
    train: [experiment=mulvprl_explore]
    fly: []
    reuse: explore_confirm
  N_last:
    about: MulVPRL-Explore with stage I's last epoch (stages.contrastive.monitor=null).
    train: [experiment=mulvprl_explore, stages.contrastive.monitor=null]
    fly: []
  A:
    about: MulVPRL as the paper has it, the authors' controller.
    train: [experiment=mulvprl]
    fly: []
    reuse: explore_confirm
