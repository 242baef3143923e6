# Issue #26's confirmation of its screen (docs/experiments/explore_screen.md): the screen's best
# arm as our system (D, now experiment=mulvprl_explore), the recovery on MulVPRL (B) and MulVPRL as
# the paper has it (A), at training seeds 0-9 on the development suite, flight seed 0.
#   mulvprl-study conf/study/explore_confirm.yaml
# Declared on 2026-12-22, before its runs: two confirmatory comparisons with A, on exploration (each
# training seed's share of the rooms, offices and dead end explored), Holm over the study's three
# comparisons. N flies with the recovery its checkpoints carry; N_law flies N's checkpoints with the
# authors' law, which separates the controller from the model and data (the screen's C). Left out,
# with the screen's reasons: A_prime (the tie-break alone did not help MulVPRL: -0.04 suite success)
# and the free-space heads E and F (no better than D at 3 seeds). The sealed suite is flown once
# afterwards, at fresh training seeds 10-19, for the decision this study supports.
# experiment=mulvprl_explore in this file is the one of before 2026-12-25, whose stage I kept
# its epoch of least val/loss: that is what arm N trained. Since explore_last_seal, it keeps the
# last epoch, so a new seed of N would be another training; mulvprl-study refuses to train one.
name: explore_confirm
suite: development
flight_seeds: [0]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
reference: A
metric: exploration
confirmatory: [N, B]
arms:
  A:
    about: MulVPRL as the paper has it, today's data, the authors' controller.
    train: [experiment=mulvprl]
    fly: []
  B:
    about: A's checkpoints with the recovery behaviour.
    checkpoint_of: A
    fly: [controller.recovery.enabled=true]
  N:
    about: "MulVPRL-Explore: the categorical head on the expert's tie-break data, flown with the recovery its checkpoints carry."
    train: [experiment=mulvprl_explore]
    fly: []
  N_law:
    about: N's checkpoints with the authors' law (the recovery its checkpoints carry turned off).
    checkpoint_of: N
    fly: [controller.recovery.enabled=false]
