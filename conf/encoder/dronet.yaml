# DroNet's encoder: ResNet8 trunk, then Flatten, ReLU, Dropout(0.5); its size follows the input.
_target_: mulvprl.models.DroNetEncoder
input_size: ${input_size:${data}}
dropout: 0.5
