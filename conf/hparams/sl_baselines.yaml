# Nvidia CNN+SL and 3D LSTM+SL (steering only, MSE). Their papers give no optimiser settings we
# could reuse, so DroNet's are used: Adam 1e-3, Keras decay 1e-5, 100 epochs. `sim` is ours.
hdin: &sl
  beta: null  # steering only
  hard_mining: null
  l2: 0.0
  train: {lr: 1.0e-3, lr_decay: 1.0e-5, epochs: 100}
dronet: *sl
sim:
  beta: null
  hard_mining: null
  l2: 0.0
  train: {lr: 1.0e-3, lr_decay: 1.0e-4, epochs: 8}
