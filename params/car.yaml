# OIL: the car setup, in ROS 2 parameter-file format
# (`oil node NAME --ros-args --params-file params/car.yaml`; `oil ... --params params/car.yaml`).
# Every value shown is what the commands use; a file may set only some of them.
# Where a value is not the paper's, its comment says so, and how it was chosen.

simulator:
  ros__parameters:
    rate_hz: 60.0                # physics and control rate
    car:
      mass_kg: 1200.0
      yaw_inertia: 1800.0
      cg_to_front_m: 1.2
      cg_to_rear_m: 1.4
      max_steer_deg: 30.0
      steer_rate_deg_s: 240.0
      engine_force_n: 3000.0
      engine_power_w: 60000.0
      brake_force_n: 12000.0
      drag_coefficient: 0.45
      rolling_resistance_n: 150.0
      cornering_stiffness_front: 70000.0
      cornering_stiffness_rear: 80000.0
      friction: 0.9              # grip limit ~ 0.9 g of lateral acceleration
      pacejka_shape: 1.4
      length_m: 4.2
      width_m: 1.8
    camera:                      # pinhole, 90 degree horizontal field of view
      width: 320
      height: 180
      fx: 160.0
      fy: 160.0
      cx: 160.0
      cy: 90.0
      mount_position: [0.5, 0.0, 1.3]   # forward, left, up from the car's centre, metres
      mount_pitch_deg: -6.0
    waypoints:
      first_m: 5.0               # first waypoint 5 m ahead along the lane centre
      spacing_m: 5.0             # then every 5 m: 5, 10, 15, 20, 25 m

evaluator:
  ros__parameters:
    car_checkpoint_timeout_s: 15.0   # paper: reset at the next checkpoint after 15 s
    uav_gate_timeout_s: 10.0
    uav_laps: 2
    gate_capture_sizes: 3.0
    trajectory_stride: 2


# OIL and the baselines (`oil train`, and the supervisor node of the ROS 2 graph).
supervisor:
  ros__parameters:
    max_env_steps: 800000        # paper: train to convergence or at most 800k steps
    oil:
      rollout_steps: 300          # N (paper: car 300, UAV 200)
      act_steps: 60              # J
      max_rehearsals: 5          # I (paper: 50). Chosen by `oil tune` on validation tracks, never the
                                 # test tracks: at 50 the learner spends ~31 rehearsals a round and acts
                                 # 71 rounds in 800k steps, about one lap of one training track (docs/oil-claim.md)
      eps_fraction: 0.1          # eps = -0.1 |V(t*)| with several teachers, 0 with one
      updates_per_rehearsal: 100 # Adam updates on D after each rehearse rollout
      missed_gate_terminal: false  # UAV only
    train:                       # control MLP {64, 32, 16}, dropout 0.5 on the second layer
      learning_rate: 0.0001      # paper: Adam, 1e-4
      batch_size: 64
      dropout: 0.5
      seed: 0
    reward:
      alpha: 0.05                # car: zeta / (alpha * sum e + 1) (paper: 0.5, for its own units; chosen by
                                 # `oil tune` with max_rehearsals: lower trades centre error for speed)
      uav_alpha: 0.3             # UAV only
      penalty: -15000.0
      ddpg_e_norm: 15.0
      ddpg_v_norm: 800.0
      ddpg_beta_car: 0.0
      ddpg_beta_uav: 1.0
      ddpg_penalty: -0.2
    bc_laps: 1
    updates_per_1k_samples: 300
    dagger_steps_per_iter: 3000
    ddpg:                        # DDPG baseline: actor and critic {64, 32, 16}
      actor_learning_rate: 0.0001
      critic_learning_rate: 0.001
      discount: 0.99
      target_mix: 0.001          # tau of the target networks
      batch_size: 64
      replay_capacity: 200000
      warmup_steps: 2000         # env steps before the first update
      steps_per_update: 1        # env steps per update of actor and critic
      noise_theta: 0.15          # Ornstein-Uhlenbeck exploration
      noise_sigma: 0.2
      episode_steps: 1000        # time limit of an episode (bootstrapped)
      car_fixed_throttle: 0.5    # paper: gas fixed at E = 0.5, only steering learned

# Five imperfect PID teachers. Steering: PID on the bearing of waypoint
# `lookahead`; speed: PID towards min(cruise_speed, sqrt(corner_accel / curvature)).
teacher_1:
  ros__parameters:
    name: teacher1
    character: precise and slow - steers hard at the nearest waypoint, takes every curve gently
    lookahead: 0
    steer_kp: 2.4
    steer_ki: 0.1
    steer_kd: 0.1
    cruise_speed: 12.0
    corner_accel: 3.0
    min_speed: 6.0
    speed_kp: 0.5
    speed_ki: 0.1

teacher_2:
  ros__parameters:
    name: teacher2
    character: reckless - flat out, barely brakes for curves, leaves the road in tight turns
    lookahead: 2
    steer_kp: 1.3
    steer_ki: 0.0
    steer_kd: 0.05
    cruise_speed: 27.0
    corner_accel: 9.5
    min_speed: 12.0
    speed_kp: 0.6
    speed_ki: 0.0
teacher_3:
  ros__parameters:
    name: teacher3
    character: balanced - quick on straights, brakes for curves, a little loose on the line
    lookahead: 2
    steer_kp: 1.3
    steer_ki: 0.05
    steer_kd: 0.1
    cruise_speed: 21.0
    corner_accel: 6.0
    min_speed: 8.0
    speed_kp: 0.5
    speed_ki: 0.05

teacher_4:
  ros__parameters:
    name: teacher4
    character: fast corner-cutter - aims far ahead, so it drifts off the centre in turns
    lookahead: 3
    steer_kp: 1.0
    steer_ki: 0.0
    steer_kd: 0.05
    cruise_speed: 25.0
    corner_accel: 7.0
    min_speed: 9.0
    speed_kp: 0.5
    speed_ki: 0.05

teacher_5:
  ros__parameters:
    name: teacher5
    character: late braker - precise on straights, very fast, overshoots tight turns
    lookahead: 0
    steer_kp: 2.5
    steer_ki: 0.0
    steer_kd: 0.0
    cruise_speed: 28.0
    corner_accel: 10.5
    min_speed: 10.0
    speed_kp: 0.6
    speed_ki: 0.0