# DroNet+SL, from DroNet's public code (Loquercio et al. 2018): Adam 1e-3 with Keras decay 1e-5,
# 100 epochs, β decay 1/10 from epoch 10, L2 1e-4 on the residual blocks' 3×3 kernels, hard
# mining (k floors 10 for MSE, 5 for BCE; sum of the top min(k, n) over k, k of the previous
# epoch), augmentation (experiment file). The same on both datasets; `sim` is ours, sized for a
# 2-core CPU.
hdin: &dronet
  beta: {_target_: mulvprl.losses.BetaSchedule, decay: 0.1, epoch0: 10}
  hard_mining: &hard_mining {_target_: mulvprl.losses.HardMining, mse_floor: 10, bce_floor: 5}
  l2: 1.0e-4
  train: {lr: 1.0e-3, lr_decay: 1.0e-5, epochs: 100}
dronet: *dronet
sim:
  beta: {_target_: mulvprl.losses.BetaSchedule, decay: 1.0, epoch0: -1}
  hard_mining: *hard_mining
  l2: 1.0e-4
  train: {lr: 3.0e-3, lr_decay: 1.0e-4, epochs: 8}
