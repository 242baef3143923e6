# Issue #26, part 5: does the validation split see it when a collision head reads free views as
# walls? MulVPRL-Explore as it is since explore_last_seal (experiment=mulvprl_explore, stage I's
# last epoch) at the development seeds 0-9, trained again, so that each training stores its
# validation free-view false alarms (val/coll_false_alarm_free, kept in curves.csv since
# 2026-12-25) beside its test false alarms and its flights.
#   mulvprl-study conf/study/free_view_signal.yaml
# Declared on 2026-12-25, before its runs. One arm, no comparison: it measures a signal and
# decides nothing. Its per-seed table puts each training's validation and test false alarms
# beside its suite success. It trains explore_last's N_last configuration again, on another
# machine than most of those seeds (the records name each CPU), so its seeds also show how much
# a machine moves a training.
name: free_view_signal
suite: development
flight_seeds: [0]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
reference: explore
metric: success
confirmatory: []
arms:
  explore:
    about: "MulVPRL-Explore as shipped since explore_last_seal (stage I's last epoch), flown with the recovery its checkpoints carry."
    train: [experiment=mulvprl_explore]
    fly: []
