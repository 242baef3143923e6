# @package _global_
# DeepExplorer+SIL (He et al. 2023, retrained for steering regression as the paper does):
# ResNet18 per frame → 2-layer LSTM(512) → Linear(512, 512) predicts z'_{t+1}; head
# Linear(1024, 512)-ReLU-BN-Linear(512, 1) on [z_t ⊕ z'_{t+1}]. 10 consecutive frames; one stage
# MSE(steering) + MSE(z'_{t+1}, Enc(x_{t+1})).
defaults:
  - /hparams/deepexplorer@hparams
  - /encoder/resnet18@backbone.encoder
  - /temporal/lstm@backbone.temporal
  - /stage/imitation@stages.train

hp: ${hparams.${data.name}}

data:
  history: 9
  step: 1
  future: true

backbone:
  _target_: mulvprl.models.DeepExplorerNet
  predictor: {_target_: torch.nn.Linear, in_features: 512, out_features: 512}
  head: {_target_: mulvprl.models.DeepExplorerHead, feature_dim: 512, hidden_dim: 512}
