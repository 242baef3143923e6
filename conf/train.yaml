# mulvprl-train: one system (experiment) on one dataset (data), stage after stage.
# `mulvprl-train` alone is the quickstart: MulVPRL on the built-in simulator, sized for a 2-core CPU.
defaults:
  - _self_
  - paths: default
  - hydra: default
  - data: sim
  - trainer: default
  - logger: csv
  - callbacks: default
  - experiment: mulvprl
  - protocol: null  # sim | paper: the paper protocol's budget (mulvprl-paper, docs/RESULTS.md)
  - preset: null     # table6: the paper's Table 6 setting (HDIN, mirrored training data)
  - launcher: null   # slurm | local_parallel (pip install "mulvprl[cluster]")
  - hparams_search: null   # an Optuna search: mulvprl-train -m hparams_search=mulvprl_sim
  - debug: null

# The system's name is its experiment file's (conf/experiment/<name>.yaml, or a file of your own on
# hydra.searchpath): it names the run directory, metrics.json's "system" and the loggers' runs.
system: ${system_name:${hydra:runtime.choices.experiment}}
seed: 0
# Rerunning the same command continues an unfinished run and leaves a finished one alone;
# resume=false discards the run directory's checkpoints and trains from scratch.
resume: true
# Print the results table at the end.
report: true
# What mulvprl-train returns, for a sweeper to optimise (conf/hparams_search/): this validation
# metric of the final stage, at its last validation epoch (e.g. val/loss); null returns nothing.
optimized_metric: null
# bf16 autocast where the hardware has native bfloat16 (trainer.precision, mulvprl.precision):
# ~2.5x faster CPU steps at 324x244, but bf16-trained quickstart models flew worse than float32
# ones in all 4 seeds compared (docs/BENCHMARKS.md), so it is opt-in.
mixed_precision: false
# Reuse freed CPU memory instead of handing it back to the OS every step (glibc only;
# mulvprl.allocator): ~1.8x faster CPU training steps, the process keeps its peak memory.
keep_freed_memory: true
# Closed-loop validation (docs/flight.md): after every validation epoch of the final stage, fly the
# model through `worlds` (an integer: the first N worlds of the validation split as recorded with
# the data's recorder options, data.simulate's or the dataset's recording.json, scale and seed
# replaced where set here; or a list of named worlds, e.g. [corridor1, deadend]) for at most
# time_limit_s simulated seconds each, with mulvprl-fly's default controller, and log
# val/flight_success (share within 2 m of the centreline's end) and val/flight_progress (mean share
# of the centreline flown). monitor: true keeps the final stage's checkpoint that flew furthest
# (val/flight_progress, mode max) instead of stage's own monitor.
flight_validation:
  enabled: false
  worlds: 3
  scale: ${oc.select:data.simulate.scale,null}
  seed: ${oc.select:data.simulate.seed,null}
  time_limit_s: 300.0
  monitor: true
# DAgger (docs/training.md): rounds > 0 flies the trained policy through the training worlds
# (`worlds`: null = all the data's training worlds, N = the first N; scale and seed as for
# flight_validation), flights_per_world flights each (the first from the start, the others from
# random centreline points), each for at most time_limit_s (or trapped: no progress in
# trap_time_s), labels the states it visited with the expert's steering and the data's collision
# rule, adds them to the training split (flights of at least min_frames frames), and trains again:
# every stage (retrain: all) or only the final one on round 0's earlier stages (retrain: final).
# Round r lives in <run dir>/round<r>/ (its dataset in round<r>/data/); a rerun continues where it
# stopped.
dagger:
  rounds: 0
  retrain: all
  worlds: null
  scale: ${oc.select:data.simulate.scale,null}
  seed: ${oc.select:data.simulate.seed,null}
  flights_per_world: 1
  time_limit_s: 60.0
  trap_time_s: 10.0
  min_frames: 10
# After the final stage's test, fit the collision head's temperature (p_coll = sigmoid(logit/T)) on
# the validation split's collision frames with the final best checkpoint and write
# <final stage>/best.calibration.json beside it (T; NLL, ECE, Brier before and after, on validation
# and on the held-out test split), where mulvprl-fly calibration=auto finds it; metrics.json gets
# calibration/*. A system without a collision head skips it. An existing checkpoint:
# mulvprl-eval ckpt=... calibrate=true.
calibrate_coll: false
# Host memory on CPU (mulvprl.memory): before each stage the peak of a training step is estimated;
# above budget_gb (or the memory available) the encoders recompute their activations in the
# backward pass instead of keeping them (checkpointing: auto | always | never), and a step that
# still does not fit stops with a one-line error before training.
memory:
  budget_gb: 16
  checkpointing: auto
