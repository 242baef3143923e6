# DeepExplorer+SIL and DeepExplorer_MulVPRL (He et al. 2023, retrained for steering regression as
# the paper does), with DeepExplorer's optimiser (its train/train_explorer.py): Adam lr 5e-4, betas
# (0.9, 0.999) (torch's default), amsgrad, no weight decay, StepLR halving the lr every 40 epochs.
# The paper gives no epoch count for the retraining: 100 as for DroNet (DeepExplorer's code trains
# 71). `sim` is ours.
hdin: &deepexplorer
  l2: 0.0
  train: {lr: 5.0e-4, step_size: 40, gamma: 0.5, epochs: 100}
dronet: *deepexplorer
sim:
  l2: 0.0
  train: {lr: 5.0e-4, step_size: 40, gamma: 0.5, epochs: 8}
