name: paper_ablation_heads-heads4_s1
seed: 1
run_root: runs
results_dir: ''
scene:
  image_scale: 0.5
  screws:
  - 4
  - 6
  - 8
  other_screws: false
  calibration_std: 0.003
  encoder_bits: 14
  actuator_kp:
  - 600.0
  - 400.0
  - 100.0
  - 50.0
  actuator_damping:
  - 30.0
  - 20.0
  - 4.0
  - 2.0
  torso_cam_pos:
  - 0.1
  - -0.04
  - 0.15
  torso_cam_target:
  - 0.42
  - -0.06
  - 0.09
  head_yaw: -0.14
  head_pitch: 0.54
  grasp_offset: 0.004
  grasp_tilt: 0.03
  misalignment: 0.035
  fixture_range: 0.03
  fixture_yaw_range: 0.15
  slot_angle_range: 0.5
  head_yaw_range: 0.05
  head_pitch_range: 0.04
  randomize_lighting: true
  lighting:
    gain:
    - 0.6
    - 1.3
    gain_draw: uniform
    direction_jitter: 0.5
    tint: 0.1
  randomize_materials: true
  clutter_objects: 4
  camera_noise_std: 3.0
  exposure_range: 0.15
  fovea:
    size: 192
    scale: 1.0
data:
  groups: 300
  points_min: 15
  points_max: 25
  band_edges:
  - 0.0
  - 0.016
  - 0.032
  - 0.064
  - 0.128
  beyond_fraction: 0.04
  max_distance: 0.15
  beside_head: false
  beside_head_clearance: 0.0005
  visited: ''
  visited_fraction: 0.0
  alignment_noise: 0.0002
  val_fraction: 0.1
  test_fraction: 0.1
  splits:
  - val
  - test
  renderer: warp
  pipeline: device
  batch_groups: 60
  ik_batch: 6144
  ik_jacobian: analytic
  render_batch: 1024
  workers: 4
  image_compression: lzf
  path: ''
model:
  name: det_mph
  stage_sizes:
  - 2
  - 2
  - 2
  - 2
  base_width: 64
  share_backbone: false
  d_model: 256
  num_heads: 8
  enc_layers: 4
  dec_layers: 4
  ff_dim: 1024
  dropout: 0.1
  mlp_hidden: 256
  head_mu:
  - 0.008
  - 0.024
  - 0.048
  - 0.096
  head_sigma:
  - 0.008
  - 0.008
  - 0.016
  - 0.032
  head_alpha:
  - 1.6
  - 1.0
  - 1.0
  - 1.0
  head_gain: inverse_mu
  single_head_gain: 20.0
  output_clip: 3.0
  stem: conv
  norm_groups: 32
  pretrained_backbone: ''
  compute_dtype: bfloat16
  attention: auto
train:
  epochs: 10
  batch_size: 256
  lr: 0.0001
  lr_scaling: sqrt
  lr_base_batch: 32
  weight_decay: 0.0001
  warmup_steps: 100
  schedule: cosine
  grad_clip: 1.0
  loss_k: 3.0
  benchmark_weight: 0.0
  augment: true
  shift_pixels: 8
  micro_batches: 1
  eval_every: 1
  checkpoint_every: 5
  prefetch: 2
  distributed: false
  source: online
  online:
    batch_groups: 240
    buffer_groups: 480
    reuse: 4.0
    epoch_groups: 480
control:
  estimator_hz: 10.0
  control_hz: 50.0
  physics_dt: 0.002
  gain: 1.5
  max_speed: 0.05
  inference_latency: 0.03
  reference: command
  ik_tolerance: 1.0e-06
  ik_restarts: 3
  ik_restart_spread: 0.1
  ik_rotation_weight: 0.1
  max_joint_speed: 1.0
  workspace_half_size: 0.2
  workspace_floor: 0.005
  max_estimate: 0.18
  converge_threshold: 0.0005
  converge_ticks: 10
  converge_on: median
  time_limit: 15.0
eval:
  trials: 30
  start_min: 0.03
  start_max: 0.1
  start_elevation: 0.3
  start_in_view: true
  tool_contacts: true
  seed_offset: 1000000
  blade_thickness_ratio: 0.8
  blade_width_ratio: 0.8
  max_tilt: 0.07
  workers: 15
  batch: 5
  gif_trials: 0
  renderer: ''
  estimator: model
  oracle_noise: 0.0
  record_whole_trials: false
