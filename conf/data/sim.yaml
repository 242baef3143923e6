# The built-in simulator's dataset (SPEC §6), recorded on first use into paths.data_dir and reused.
_target_: mulvprl.datamodules.NavigationDataModule
name: sim
root: ${paths.data_dir}/sim/${data.simulate.scale}-s${data.simulate.seed}-${data.width}x${data.height}
simulate:
  scale: small
  seed: 0
  image_format: jpg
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
