# DroNet (paper Table 1): greyscale, resize to 320x240, bottom-centred 200x200 crop (rows 40:240,
# columns 60:260). Point it at the dataset: data.root=DIR.
_target_: mulvprl.datamodules.NavigationDataModule
name: dronet
root: ???
simulate: null
width: 320
height: 240
crop: [40, 240, 60, 260]
history: 3
step: 2
future: true
start: skip
batch_size: 32
eval_batch_size: ${data.batch_size}
num_workers: 2
steer_fraction: null
# Tables 2–5 of the paper train without mirroring; Table 6 mirrors HDIN: preset=table6.
mirror_train: false
seed: ${seed}
cache_dir: ${paths.cache_dir}
