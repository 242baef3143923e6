# mulvprl-export: the deployable graphs of a trained system, checked against PyTorch (docs/flight.md).
#   mulvprl-export ckpt=outputs/runs/mulvprl/sim/default/head/best.ckpt format=onnx quantize=int8
ckpt: ???           # a .ckpt written by mulvprl-train
format: onnx        # onnx | torchscript
quantize: null      # null | int8 (ONNX Runtime static quantisation, calibrated on validation frames)
out: null           # folder for the files; null: <ckpt folder>/<ckpt name>-export
check_windows: 32   # real test windows compared with PyTorch
calibration_windows: 64
metrics: true       # test-split metrics of the exported (and int8) graph, vs PyTorch
fps_seconds: 2.0    # how long each frames/s measurement runs
threads: 1          # CPU threads for PyTorch and ONNX Runtime

defaults:
  - _self_
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled

hydra:
  run:
    dir: .
  output_subdir: null
