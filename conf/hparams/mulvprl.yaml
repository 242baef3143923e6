# Paper Table 1, per dataset (selected by data.name): τ and the β schedule of both stages, each
# stage's optimiser. `sim` is ours: sized so that the quickstart learns within a few minutes on a
# 2-core CPU.
hdin:
  temperature: 0.25
  beta: {_target_: mulvprl.losses.BetaSchedule, decay: 0.3333333333333333, epoch0: 3}
  contrastive: {lr: 1.0e-3, lr_decay: 1.0e-4, epochs: 100}
  head: {lr: 1.0e-3, lr_decay: 1.0e-4, epochs: 50}
dronet:
  temperature: 0.20
  beta: {_target_: mulvprl.losses.BetaSchedule, decay: 0.2, epoch0: 5}
  contrastive: {lr: 1.0e-3, lr_decay: 1.0e-5, epochs: 50}
  head: {lr: 1.0e-3, lr_decay: 1.0e-4, epochs: 50}
sim:
  temperature: 0.25
  beta: {_target_: mulvprl.losses.BetaSchedule, decay: 1.0, epoch0: -1}
  contrastive: {lr: 3.0e-3, lr_decay: 1.0e-4, epochs: 4}
  head: {lr: 1.0e-2, lr_decay: 1.0e-4, epochs: 4}
