flight_validation:
  enabled: false
  worlds: 3
  scale: ${oc.select:data.simulate.scale,null}
  seed: ${oc.select:data.simulate.seed,null}
  time_limit_s: 300.0
  monitor: true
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
memory:
  budget_gb: 16.0
  checkpointing: auto
system: ${system_name:${hydra:runtime.choices.experiment}}
seed: 16
resume: true
report: false
flight:
  controller:
    recovery:
      enabled: true
optimized_metric: null
mixed_precision: false
keep_freed_memory: true
calibrate_coll: false
calibrate_force: false
paths:
  root_dir: ${abspath:${oc.env:MULVPRL_ROOT,.}}
  output_dir: ${paths.root_dir}/outputs
  data_dir: ${paths.output_dir}/datasets
  cache_dir: ${paths.output_dir}/cache
data:
  simulate:
    scale: small
    seed: 0
    image_format: jpg
    collision_label: distance
    collision_threshold_m: 1.0
    ttc_s: 2.5
    flight_speed_mps: null
    free_view_share: 0.3
    randomise: false
    apply_to:
    - training
    - validation
    world_mix:
    - 0.5
    - 0.35
    - 0.15
    recovery_share: 0.0
    open_start_m:
    - 3
    - 10
    expert_tie_break: ${oc.select:sim_recorder.expert_tie_break,none}
    free_space_headings: ${data.free_space_headings}
    free_space_span_deg: 80.0
    free_space_m: 2.0
  _target_: mulvprl.datamodules.NavigationDataModule
  name: sim
  root: ${paths.data_dir}/sim/${sim_dataset:${data.simulate},${data.width},${data.height}}
  width: 128
  height: 96
  crop: null
  history: 3
  step: 2
  future: true
  start: skip
  batch_size: 48
  eval_batch_size: ${data.batch_size}
  num_workers: 0
  steer_fraction: null
  mirror_train: true
  seed: ${seed}
  cache_dir: ${paths.cache_dir}
  free_space_headings: 0
trainer:
  _target_: lightning.pytorch.Trainer
  accelerator: auto
  devices: 1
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
  enable_model_summary: false
  use_distributed_sampler: false
logger:
  csv:
    _target_: mulvprl.training.loggers.HistoryCSVLogger
    _partial_: true
callbacks:
  best_checkpoint:
    _target_: mulvprl.lightning_modules.BestCheckpoint
    _partial_: true
    save_top_k: 1
    save_last: false
  last_checkpoint:
    _target_: mulvprl.lightning_modules.LastCheckpoint
    _partial_: true
    every_n_train_steps: 50
  progress_bar:
    _target_: mulvprl.training.console.StageProgressBar
    _partial_: true
  learning_rate:
    _target_: lightning.pytorch.callbacks.LearningRateMonitor
    logging_interval: step
hparams:
  hdin:
    temperature: 0.25
    beta:
      _target_: mulvprl.losses.BetaSchedule
      decay: 0.3333333333333333
      epoch0: 3
    contrastive:
      lr: 0.001
      lr_decay: 0.0001
      epochs: 100
    head:
      lr: 0.001
      lr_decay: 0.0001
      epochs: 50
  dronet:
    temperature: 0.2
    beta:
      _target_: mulvprl.losses.BetaSchedule
      decay: 0.2
      epoch0: 5
    contrastive:
      lr: 0.001
      lr_decay: 1.0e-05
      epochs: 50
    head:
      lr: 0.001
      lr_decay: 0.0001
      epochs: 50
  sim:
    temperature: 0.25
    beta:
      _target_: mulvprl.losses.BetaSchedule
      decay: 1.0
      epoch0: -1
    contrastive:
      lr: 0.003
      lr_decay: 0.0001
      epochs: 4
    head:
      lr: 0.01
      lr_decay: 0.0001
      epochs: 4
backbone:
  encoder:
    _target_: mulvprl.models.MulVPRLEncoder
    input_size: ${input_size:${data}}
    embed_dim: 128
    dropout: 0.5
  temporal:
    _target_: mulvprl.models.GRUTemporal
    input_dim: 128
    hidden_dim: 256
  _target_: mulvprl.models.ProspectiveBackbone
  projectors:
    steer:
      _target_: mulvprl.models.KerasLinear
      in_features: 256
      out_features: 128
    coll:
      _target_: mulvprl.models.KerasLinear
      in_features: 256
      out_features: 128
stages:
  contrastive:
    module:
      _target_: mulvprl.lightning_modules.ProspectiveStage
      backbone: ${backbone}
      loss:
        _target_: mulvprl.losses.ProspectiveContrastiveLoss
        temperature: ${hp.temperature}
        beta: ${hp.beta}
        normalise_by_batch: true
      l2: 0.0001
      optimizer:
        _target_: torch.optim.Adam
        _partial_: true
        lr: ${hp.contrastive.lr}
      lr_decay: ${hp.contrastive.lr_decay}
    monitor: null
    trainer:
      max_epochs: ${hp.contrastive.epochs}
  head:
    init_from: contrastive
    module:
      _target_: mulvprl.lightning_modules.SupervisedStage
      backbone: ${backbone}
      heads:
        _target_: mulvprl.models.CategoricalTaskHeads
        in_dim: 128
        tasks:
        - steer
        - coll
        bins: 9
        limit: 1.0
        decode: mode
      freeze_backbone: true
      cache_features: true
      loss:
        _target_: mulvprl.losses.CategoricalMulSLLoss
        beta: ${hp.beta}
        limit: ${..heads.limit}
        encoding: soft
      l2: 0.0
      optimizer:
        _target_: torch.optim.Adam
        _partial_: true
        lr: ${hp.head.lr}
      lr_decay: ${hp.head.lr_decay}
    monitor: val/loss
    trainer:
      max_epochs: ${hp.head.epochs}
hp: ${hparams.${data.name}}
sim_recorder:
  expert_tie_break: free_space
