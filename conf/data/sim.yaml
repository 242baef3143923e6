# The built-in simulator's dataset (SPEC §6), recorded on first use into paths.data_dir and reused.
_target_: mulvprl.datamodules.NavigationDataModule
name: sim
# <scale>-s<seed>-<W>x<H>-<8 hex>: the hash covers every option of data.simulate and the frame size,
# so other options record another dataset; one whose recording.json disagrees is refused.
root: ${paths.data_dir}/sim/${sim_dataset:${data.simulate},${data.width},${data.height}}
# Every recorder option (docs/simulator.md, "Options"); mulvprl-simulate takes the same ones.
# The defaults record what mulvprl recorded before the options existed.
simulate:
  scale: small          # tiny | small | paper
  seed: 0
  image_format: jpg     # jpg | png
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
# Native size: the recorder renders at width x height, so frames are not resampled. 128x96 keeps
# the quickstart within minutes on a 2-core CPU; data.width=324 data.height=244 renders the
# Crazyflie AI-deck camera's size (the scene and field of view are the same at any size).
width: 128
height: 96
crop: null
# Sequence windows [t-kn, ..., t] (+ t+n); experiments set these.
history: 3
step: 2
future: true
start: skip
batch_size: 48
eval_batch_size: ${data.batch_size}
num_workers: 0
steer_fraction: null
mirror_train: true
seed: ${seed}
cache_dir: ${paths.cache_dir}
