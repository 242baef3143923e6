# @package _global_
# Optuna search (TPE) over MulVPRL's temperature and learning rates on the simulator, minimising
# the final stage's val/loss (pip install "mulvprl[search]"):
#   mulvprl-train -m hparams_search=mulvprl_sim [hydra.sweeper.n_trials=40]
# Every trial is a run of its own (outputs/runs/mulvprl/sim/<sampled values>/). The study is stored
# in outputs/searches/mulvprl_sim.db: rerunning the command adds n_trials trials to it.
defaults:
  - override /data: sim
  - override /hydra/sweeper: optuna
  - override /hydra/sweeper/sampler: tpe

optimized_metric: val/loss

hydra:
  sweeper:
    direction: minimize
    study_name: mulvprl_sim
    storage: ${sqlite_url:${paths.output_dir}/searches/${hydra.sweeper.study_name}.db}
    n_trials: 20
    n_jobs: 1  # one trial at a time: each is sampled knowing every earlier result
    sampler:
      seed: ${seed}
      n_startup_trials: 8
    params:
      hparams.sim.temperature: interval(0.05, 0.5)
      hparams.sim.contrastive.lr: tag(log, interval(3.0e-4, 1.0e-2))
      hparams.sim.head.lr: tag(log, interval(1.0e-3, 3.0e-2))
