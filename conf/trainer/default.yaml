# Shared by every stage. A key set here (not null) applies to all stages; a stage's own
# `stages.<name>.trainer.<key>` applies where this is null (e.g. the per-stage epochs of Table 1).
_target_: lightning.pytorch.Trainer
accelerator: auto
devices: 1
# 32-true unless mixed_precision=true: then bf16-mixed where bfloat16 is native (Ampere+ GPUs,
# CPUs with AVX512-BF16/AMX), else 32-true. A value set here (trainer.precision=...) wins.
precision: ${auto_precision:${.accelerator},${mixed_precision}}
max_epochs: null
max_steps: -1
limit_train_batches: null
limit_val_batches: null
limit_test_batches: null
num_sanity_val_steps: 0
log_every_n_steps: 10
deterministic: false
benchmark: null
gradient_clip_val: null
# true: each stage's model summary (layers, parameters) in the log, console and train.log.
enable_model_summary: false
# The training batch sampler shards batches across processes itself (see SeededBatchSampler).
use_distributed_sampler: false
