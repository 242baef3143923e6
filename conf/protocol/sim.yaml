# @package _global_
# The paper protocol on the built-in simulator (mulvprl-paper, docs/RESULTS.md): every system
# trains the same number of optimiser steps in each stage, at 64x48, on the `small` recording,
# without mirroring (Tables 2-4; the Table 6 runs add data.mirror_train=true). The step budget
# is meant to come from the throughput screen (bench/bench_protocol.py, docs/BENCHMARKS.md §9) so
# that 15 systems x 3 seeds + 4 Table 6 systems x 3 seeds fit in 3 h on a 2-core CPU; the screens
# so far ran on a shared, loaded machine and disagree (2.7 h to 15 h at 300 steps): rerun it alone.
defaults:
  - override /logger: many  # CSV, TensorBoard and W&B (tagged protocol=...; offline without credentials)

protocol: sim
data:
  width: 64
  height: 48
  mirror_train: false
  simulate:
    scale: small
trainer:
  max_epochs: -1  # the step budget ends every stage
  max_steps: 300
