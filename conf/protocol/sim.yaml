# @package _global_
# The paper protocol on the built-in simulator (mulvprl-paper, docs/RESULTS.md): every system
# trains the same number of optimiser steps in each stage, at 64x48, on the `small` recording,
# without mirroring (Tables 2-4; the Table 6 runs add data.mirror_train=true). The step budget
# comes from the throughput screen (bench/bench_protocol.py) so that 15 systems x 3 seeds and the
# Table 6 runs fit in 3 hours on a 2-core CPU.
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
  max_steps: 100
