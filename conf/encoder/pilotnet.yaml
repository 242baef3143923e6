# Nvidia's PilotNet: 5 convolutions + FC 100-50-10 (the steering Linear(10, 1) is the head).
_target_: mulvprl.models.PilotNet
input_size: ${input_size:${data}}
