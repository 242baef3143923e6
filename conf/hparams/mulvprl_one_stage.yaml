# One-stage MulSL training of the MulVPRL structures (MulVPRL_Enc, MulVPRL_EncwithGRU; paper
# Table 3): Table 1's β schedule (inherited from hparams/mulvprl), and its stage-I learning rate,
# decay and epochs (the paper gives no separate row for one-stage training). `sim` is ours, sized
# for a 2-core CPU.
defaults:
  - mulvprl
  - _self_

hdin:
  hard_mining: null
  l2: 1.0e-4
  train: {lr: 1.0e-3, lr_decay: 1.0e-4, epochs: 100}
dronet:
  hard_mining: null
  l2: 1.0e-4
  train: {lr: 1.0e-3, lr_decay: 1.0e-5, epochs: 50}
sim:
  hard_mining: null
  l2: 1.0e-4
  train: {lr: 3.0e-3, lr_decay: 1.0e-4, epochs: 8}
