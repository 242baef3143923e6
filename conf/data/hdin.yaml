# HDIN (paper Table 1): greyscale 324x244, no crop. Point it at the dataset: data.root=DIR.
_target_: mulvprl.datamodules.NavigationDataModule
name: hdin
root: ???
simulate: null
width: 324
height: 244
crop: null
history: 3
step: 2
future: true
start: skip
batch_size: 48
eval_batch_size: ${data.batch_size}
num_workers: 2
steer_fraction: null
# Tables 2–5 of the paper train without mirroring; Table 6 mirrors HDIN: preset=table6.
mirror_train: false
seed: ${seed}
cache_dir: ${paths.cache_dir}
