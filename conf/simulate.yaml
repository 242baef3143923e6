# mulvprl-simulate: record a simulator dataset in the DroNet/HDIN layout (docs/simulator.md).
#   mulvprl-simulate out=data/sim scale=small seed=0
out: ???            # the dataset folder to create
width: 324          # any size shows the same scene (the horizontal field of view is fixed)
height: 244
overwrite: false    # replace a non-empty `out`
progress: true      # rich progress bar
pictures: false     # also write out/pictures/: a map per world and a contact sheet
# The recorder's options, as data.simulate has them (conf/data/sim.yaml; docs/simulator.md).
scale: small        # tiny (seconds, for tests) | small (quickstart) | paper (HDIN-sized)
seed: 0             # same options -> byte-identical dataset
image_format: jpg   # jpg | png
collision_label: distance  # distance: ahead < collision_threshold_m | ttc: ahead / speed < ttc_s
collision_threshold_m: 1.0
ttc_s: 2.5
flight_speed_mps: null     # ttc at this speed; null: at each frame's recorded speed
# 0.3 since the held-out suite's lever screen (docs/flight.md): without free views the models read
# long free views as collisions and halted; RecorderOptions' own 0.0 records the pre-lever bytes.
free_view_share: 0.3       # collision experiments flown along the free space (mostly label 0)
randomise: false           # true (every factor), false, or {brightness: 0.3, textures: true, ...}
apply_to: [training, validation]  # the splits free views, randomisation, world_mix, recovery vary
world_mix: [0.5, 0.35, 0.15]  # shares of corridor, rooms and office among the procedural worlds
recovery_share: 0.0     # steering experiments that start facing a wall (the expert turns back)

defaults:
  - _self_
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled

# The dataset is the only output: no run directory, no .hydra/ folder, no log file.
hydra:
  run:
    dir: .
  output_subdir: null
