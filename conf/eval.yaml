# mulvprl-eval ckpt=PATH [data=...] [split=testing]: evaluate a trained system's checkpoint on a
# split; writes metrics.json, predictions.csv and the pictures into out_dir.
defaults:
  - _self_
  - paths: default
  # null: the run's own data config (stored in the checkpoint); data=<name> evaluates elsewhere
  # (the run's sequence keys history/step/future/start are kept).
  - data: null
  # null: files only; logger=wandb / tensorboard / many also logs the metrics and pictures.
  - logger: null

ckpt: ???
split: testing  # testing or validation
# Default: <run dir>/eval/<stage>-<checkpoint name>/<split>/, where the run dir is the parent of
# the checkpoint's stage folder (one folder per evaluated checkpoint); for a checkpoint outside its
# run dir, <paths.output_dir>/eval/<checkpoint>/<split>/. A failed evaluation leaves no folder.
out_dir: ${eval_dir:${oc.select:ckpt,""},${split},${paths.output_dir}}
device: auto  # auto: cuda when available, else cpu
precision: null  # null: the run's trainer.precision (what its own test used)
epsilons: [0.05, 0.1, 0.2]  # acc_ε = mean(|ŷ − y| < ε)
pictures: true
# true: also fit the collision head's temperature on the validation split (p_coll =
# sigmoid(logit/T)) and write <ckpt stem>.calibration.json beside the checkpoint, where mulvprl-fly
# calibration=auto (not its default) finds it; metrics.json gets calibration/* (NLL, ECE, Brier
# before and after).
calibrate: false
# T minimises the validation NLL, which can make the validation ECE worse: such a T is not written
# (one line says so, with the ECE before and after; calibration_file: null) unless this is true.
calibrate_force: false
maps: [umap, tsne]  # 2-D maps of the representations; [] to skip (needs mulvprl[viz])
max_points: 3000  # samples per map (a seeded subset)
max_trajectories: 12  # panels of the steering-over-time picture
seed: 0  # for the maps' subset and layout; also fills ${seed} of a data=... config

hydra:
  run:
    dir: ${out_dir}
  # No .hydra/ here: mulvprl-compare takes a folder whose .hydra/config.yaml names a system for a
  # training run, and this folder lies inside one.
  output_subdir: null
  callbacks:  # an unwritable output folder is a one-line error, not Hydra's traceback
    output_folder_check:
      _target_: mulvprl.apps.cli.OutputFolderCheck
      hint: out_dir
  job:
    chdir: false
