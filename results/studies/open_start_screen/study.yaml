# Issue #26, part 5 (every seed flies): do collision runs that start farther from the wall make
# MulVPRL-Explore's collision head stop reading far walls as collisions?
#   mulvprl-study conf/study/open_start_screen.yaml
# Why: the seal's trainings that read free views as walls (N_last seeds 17, 18, 19 on the AMD
# EPYC with AVX2) do so confidently, 2-8.5 m from the wall ahead, on one test trajectory whose
# corridor end wall is in view (explore_last_seal.md, "Where those heads err"); the recorder's
# open-space collision runs start at most 6 m from a wall (data.simulate.open_start_m, default
# [3, 6]). Arm far starts them 3-10 m away: a run flies at most 80 frames at 0.25-0.5 m/s
# (10 Hz), so one that starts beyond 5 m ends before the 1 m threshold, all negatives that see
# a wall ahead from farther away.
# Declared on 2026-12-25, before its runs. Exploratory, no confirmatory comparison: a screen.
# Its seeds are the seal's 16-19 (16 a training with no false alarm, 17-19 the failures; they
# reproduce byte for byte on that kind of CPU), because the development seeds 0-9 have no
# failing training to screen on; the seal has been flown and decided, and a seal of what this
# screen finds needs fresh seeds (20-29). What it reads: each seed's test/coll_false_alarm_free
# and val/coll_false_alarm_free (the per-seed table) and its suite success; run it on an AMD
# EPYC with AVX2, where the failures were measured.
name: open_start_screen
suite: development
flight_seeds: [0]
seeds: [16, 17, 18, 19]
reference: explore
metric: success
confirmatory: []
arms:
  explore:
    about: "MulVPRL-Explore as shipped (stage I's last epoch), today's data, the recovery its checkpoints carry."
    train: [experiment=mulvprl_explore]
    fly: []
  far:
    about: "The same, with the open-space collision runs starting 3-10 m from the wall (data.simulate.open_start_m=[3,10])."
    train: [experiment=mulvprl_explore, "data.simulate.open_start_m=[3,10]"]
    fly: []
