# mulvprl-fly: fly a trained policy (or a reference) closed-loop through a named world, or through
# every world of a held-out suite in lockstep (docs/flight.md).
#   mulvprl-fly ckpt=outputs/runs/mulvprl/sim/default/head/best.ckpt world=corridor1
#   mulvprl-fly policy=expert world=corridor2 seed=1
#   mulvprl-fly -m ckpt=A.ckpt,B.ckpt world=corridor1,corridor2 seed=0,1,2   # a Table-7 analogue
#   mulvprl-fly ckpt=A.ckpt suite=heldout flight_seeds=[0,1]                 # the held-out suite
defaults:
  - _self_
  - paths: default
  # The references (expert, straight) fly at the frame size the simulator's data config trains at.
  - data@reference_data: sim

policy: model       # model (needs ckpt) | expert (upper bound) | straight (lower bound)
ckpt: null          # a .ckpt written by mulvprl-train
coll_ckpt: null     # collision policy for systems without a collision head (as the paper flew them)
calibration: auto   # p_coll = sigmoid(logit/T): auto (T of <ckpt stem>.calibration.json beside the
                    # checkpoint that sets the speed, if any) | none (T = 1) | PATH of such a file
world: corridor1    # corridor1 | corridor2 | deadend | office
seed: 0             # sensor and process noise; same seed -> same flight
suite: null         # heldout | heldout_small: every world of the suite (world= and seed= unused)
flight_seeds: [0]   # suite: each world flown once per seed (the noise, as seed= for one flight)
streams: null       # suite: flights stepped together by the policy (null: all of them)
noise: true         # the recorder's camera noise and the dynamics' process noise
warmup: zeros       # window before k*n+1 frames: zeros (authors' script) | repeat (first frame)
streaming: true     # false: re-encode the whole window every frame (same outputs, slower)
controller:         # Algorithm 2 as the authors' script flies it (SPEC §5); v_max 0.3 in Corridor 2
  alpha: 0.2            # low-pass gain per alpha_period_s, applied per camera frame (10 Hz) as
  alpha_period_s: 0.2   #   1-(1-alpha)^(dt/period): the script's 0.2 per 0.2 s (its 5 Hz step)
  v_max: 0.2
  s_max_deg: 40.0
  stop_threshold: null  # null: the script's plain law; 0.5: speed target 0 at p_coll >= 0.5
limits:
  max_time_s: 600.0
  trap_time_s: 20.0     # trapped: less than trap_progress_m along the free space in this time
  trap_progress_m: 0.5
  goal_zone_m: 2.0      # reached_end: progress along the centreline >= its length - this
  exploration_time_s: 120.0   # exploration worlds of a suite: flown this long
  trap_window_s: 5.0    # exploration: a step moved < trap_progress_m over this window is trapped
  max_trapped_share: 0.25     # explored: no collision and trapped at most this share of the time
camera:             # null size: the policy's training frame size (references: reference_data's)
  width: null
  height: null
  noise_std: 2.0
video: null         # null | mp4 | gif: the camera view with the predictions
threads: 1          # torch CPU threads
system: null        # filled from the checkpoint; here so that mulvprl-compare reads flight runs

hydra:
  run:
    dir: ${paths.output_dir}/flights/${fly_label:${policy},${ckpt},${coll_ckpt}}/${fly_where:${suite},${world}}/${run_slug:${hydra:job.override_dirname}}
  sweep:
    dir: ${paths.output_dir}/flights
    subdir: ${fly_label:${policy},${ckpt},${coll_ckpt}}/${fly_where:${suite},${world}}/${run_slug:${hydra:job.override_dirname}}
  callbacks:  # an unwritable output folder is a one-line error, not Hydra's traceback
    output_folder_check:
      _target_: mulvprl.apps.cli.OutputFolderCheck
      hint: paths.output_dir (or MULVPRL_ROOT)
  job:
    chdir: false
    config:
      override_dirname:
        kv_sep: "="
        item_sep: ","
        exclude_keys:
          - policy
          - ckpt
          - coll_ckpt
          - world
          - suite
          - video
          - threads
          - streams
          - system
          - paths.root_dir
          - paths.output_dir
          - paths.data_dir
          - paths.cache_dir
          - hydra.run.dir
          - hydra.sweep.dir
          - hydra.sweep.subdir
