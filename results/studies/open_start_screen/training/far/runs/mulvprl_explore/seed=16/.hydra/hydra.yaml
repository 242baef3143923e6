hydra:
  run:
    dir: /work/proto/outputs/studies/open_start_screen/runs/far/seed=16
  sweep:
    dir: ${paths.output_dir}/runs
    subdir: ${system}/${data.name}/${run_slug:${hydra:job.override_dirname}}
  launcher:
    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
      alembic:
        level: WARNING
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
    loggers:
      alembic:
        level: WARNING
  env: {}
  mode: RUN
  searchpath: []
  callbacks:
    sweep_report:
      _target_: mulvprl.apps.sweep.SweepReport
    output_folder_check:
      _target_: mulvprl.apps.cli.OutputFolderCheck
      hint: paths.output_dir (or MULVPRL_ROOT)
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra.run.dir='/work/proto/outputs/studies/open_start_screen/runs/far/seed=16'
    - hydra.mode=RUN
    task:
    - seed=16
    - experiment=mulvprl_explore
    - data.simulate.open_start_m=[3,10]
    - report=false
  job:
    name: train
    chdir: false
    override_dirname: data.simulate.open_start_m=[3,10],seed=16
    id: ???
    num: ???
    config_name: train
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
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
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/proto
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: mulvprl.conf
      schema: pkg
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/proto/outputs/studies/open_start_screen/runs/far/seed=16
    choices:
      debug: null
      hparams_search: null
      launcher: null
      preset: null
      protocol: null
      experiment: mulvprl_explore
      callbacks: default
      logger: csv
      trainer: default
      data: sim
      hydra: default
      paths: default
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: basic
      hydra/output: default
  verbose: false
