# mulvprl-simulate: record a simulator dataset in the DroNet/HDIN layout (docs/simulator.md).
#   mulvprl-simulate out=data/sim scale=small seed=0
# The recorder's options (scale, seed, width, height, image_format, collision_label, ...,
# free_view_share, randomise, apply_to, world_mix, recovery_share, open_start_m, expert_tie_break,
# free_space_headings, free_space_span_deg, free_space_m) with RecorderOptions' defaults
# (conf/schemas.py), as data.simulate has them (docs/simulator.md, "Options"); width × height is
# the size rendered: any size shows the same scene (the horizontal field of view is fixed).
defaults:
  - options/simulate_app@_global_
  - _self_
  - override hydra/job_logging: disabled
  - override hydra/hydra_logging: disabled

out: ???            # the dataset folder to create
overwrite: false    # replace a non-empty `out`
progress: true      # rich progress bar
pictures: false     # also write out/pictures/: a map per world and a contact sheet

# The dataset is the only output: no run directory, no .hydra/ folder, no log file.
hydra:
  run:
    dir: .
  output_subdir: null
