# MulVPRL's Enc (SPEC §2): DroNet's ResNet8 trunk, then ReLU, Dropout(0.5), Linear(·,128), BN.
_target_: mulvprl.models.MulVPRLEncoder
input_size: ${input_size:${data}}
embed_dim: 128
dropout: 0.5
