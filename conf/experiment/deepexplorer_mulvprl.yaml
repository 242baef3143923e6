# @package _global_
# DeepExplorer_MulVPRL (Table 3): DeepExplorer with MulVPRL's parts: ResNet8 (128-d) per frame →
# GRU(256) → Linear(256, 128) predicts z'_{t+1}; head on [z_t ⊕ z'_{t+1}]. MulVPRL's window
# (4 frames, future t+2); trained as DeepExplorer (its loss terms and optimiser, no weight decay).
defaults:
  - /hparams/deepexplorer@hparams
  - /encoder/resnet8@backbone.encoder
  - /temporal/gru@backbone.temporal
  - /stage/imitation@stages.train

hp: ${hparams.${data.name}}

data:
  history: 3
  step: 2
  future: true

backbone:
  _target_: mulvprl.models.DeepExplorerNet
  predictor: {_target_: mulvprl.models.KerasLinear, in_features: 256, out_features: 128}
  head: {_target_: mulvprl.models.DeepExplorerHead, feature_dim: 128, hidden_dim: 512}
