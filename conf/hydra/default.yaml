# Deterministic run directories: the same command always lands in the same folder, so a rerun
# resumes instead of starting over. The folder is derived from experiment, data and the overrides
# that change results (see exclude_keys).
run:
  dir: ${paths.output_dir}/runs/${system}/${data.name}/${run_slug:${hydra:job.override_dirname}}
sweep:
  dir: ${paths.output_dir}/runs
  subdir: ${system}/${data.name}/${run_slug:${hydra:job.override_dirname}}
# A failed job does not stop the sweep; all failures are listed at the end. Rerunning the sweep
# skips finished jobs (their metrics.json) and resumes interrupted ones.
callbacks:
  sweep_report:
    _target_: mulvprl.apps.sweep.SweepReport
  # An unwritable run folder is a one-line error, before Hydra writes .hydra/ and the log into it.
  output_folder_check:
    _target_: mulvprl.apps.cli.OutputFolderCheck
    hint: paths.output_dir (or MULVPRL_ROOT)
job:
  chdir: false
  config:
    override_dirname:
      kv_sep: "="
      item_sep: ","
      exclude_keys:
        - experiment
        - data
        - resume
        - report
        - optimized_metric
        - hparams_search
        - keep_freed_memory
        - logger
        - callbacks
        - paths.root_dir
        - paths.output_dir
        - paths.data_dir
        - paths.cache_dir
        - hydra.run.dir
        - hydra.sweep.dir
        - hydra.sweep.subdir
        - hydra/launcher
        - launcher
        - trainer.accelerator
        - trainer.devices
        - data.num_workers
job_logging:
  formatters:
    simple:
      format: "[%(asctime)s][%(name)s][%(levelname)s] %(message)s"
  loggers: &quiet
    # Optuna's SQLite storage (hparams_search=) logs each step of its schema migration at INFO.
    alembic: {level: WARNING}
hydra_logging:
  loggers: *quiet
