# @package _global_
# The paper protocol on the built-in simulator (mulvprl-paper, docs/RESULTS.md): every system
# trains the same number of optimiser steps in each stage, at 64x48, on the `small` recording,
# without mirroring (Tables 2-4; the Table 6 runs add data.mirror_train=true). The step budget
# comes from the throughput screen (bench/bench_protocol.py, docs/BENCHMARKS.md §9): the largest
# multiple of 10 at which 15 systems x 3 seeds + 4 Table 6 systems x 3 seeds are estimated within
# 2.7 h on a 2-core CPU, run alone (2026-12-16: 400 steps, 2.70 h; DeepExplorer+SIL is 2/3 of it).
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
  max_steps: 400
