# Issue #26's seal, as explore_last.yaml's declaration said it would be: MulVPRL as the paper has
# it (A) and MulVPRL-Explore with stage I's last epoch (N_last) flown once on the sealed test
# suite, at fresh training seeds 10-19 that no screen or confirmation has seen.
#   mulvprl-study conf/study/explore_last_seal.yaml
# Declared on 2026-12-25, after the development-suite screen explore_last (all 10 seeds) and
# before any flight of the sealed suite; it replaces explore_seal.yaml (A against N, withdrawn
# before its runs: docs/experiments/explore_last.md says why). One confirmatory comparison,
# N_last - A on exploration (each training seed's share of the sealed suite's rooms and offices
# explored), Welch's t on the training seeds. Every flight appends its line, with this decision,
# to results/ledger.jsonl.
name: explore_last_seal
suite: sealed
decision: "final: MulVPRL-Explore with stage I's last epoch (experiment=mulvprl_explore stages.contrastive.monitor=null) vs MulVPRL on exploration, issue 26"
flight_seeds: [0]
seeds: [10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
reference: A
metric: exploration
confirmatory: [N_last]
arms:
  A:
    about: MulVPRL as the paper has it, today's data, the authors' controller.
    train: [experiment=mulvprl]
    fly: []
  N_last:
    about: MulVPRL-Explore with stage I's last epoch, flown with the recovery its checkpoints carry.
    train: [experiment=mulvprl_explore, stages.contrastive.monitor=null]
    fly: []
