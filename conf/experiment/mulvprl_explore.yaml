# @package _global_
# MulVPRL-Explore (beyond the paper; docs/systems.md): issue 26's screen's best arm, D, as one
# system. MulVPRL's stage I (SupCR + β·SupCon) and collision head, unchanged; the categorical
# steering head (K bins, cross-entropy, decoded by the mode), so that a view with two ways commits
# to one; on the simulator, trained on the expert's free-space tie-break; flown with the recovery
# behaviour, a flight setting its checkpoints carry (mulvprl-fly ckpt=... needs no flag; a
# controller.recovery.* key on the command line wins). Screen: docs/experiments/explore_screen.md.
# Stage I keeps its last epoch (decided on the sealed suite, docs/experiments/explore_last_seal.md;
# until then it kept its epoch of least val/loss, which is what explore_screen, explore_confirm
# and the N arm of explore_last trained).
defaults:
  - mulvprl_categorical

# data=sim: the expert turns to the side with the more free space where both are open
# (conf/data/sim.yaml); HDIN and DroNet data keep their pilots' labels.
sim_recorder:
  expert_tie_break: free_space

# Its least val/loss on the validation worlds kept an early epoch at some seeds, and a head on
# such an epoch read free views as collisions (docs/experiments/explore_last.md).
stages:
  contrastive:
    monitor: null

flight:
  controller:
    recovery:
      enabled: true
