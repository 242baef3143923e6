#!/usr/bin/env bash
# GPU check, a few minutes on one GPU: the training step of MulVPRL at 324×244 with each option
# (fp32 reference, channels-last, bf16 autocast, fused Adam, torch.compile) at batch 48 and 256,
# with sequences/s and peak GPU memory (bench/results/train_step_cuda.json), a profile of the
# bf16 step at batch 256 (bench/results/train_step_profile_cuda_bf16.txt), then a smoke run of
# the real training app on the GPU with mixed_precision=true (bf16-mixed where native).
#   bash bench/gpu.sh            # from the repository root, with the project's venv installed
set -euo pipefail
PY=${PY:-.venv/bin/python}
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv
"$PY" -c "import torch; assert torch.cuda.is_available(), 'no CUDA device visible to torch'; print(torch.__version__, torch.version.cuda, torch.cuda.get_device_name())"
"$PY" bench/bench_train_step.py --device cuda --batch 48 256 --compile
"$PY" bench/bench_train_step.py --device cuda --batch 256 --profile --bf16
"$PY" -m mulvprl.apps.train trainer=gpu debug=smoke mixed_precision=true paths.output_dir=outputs/gpu-check \
  '~callbacks.progress_bar'
cat outputs/gpu-check/runs/mulvprl/sim/*/metrics.json
