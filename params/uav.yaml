# OIL: the racing-UAV setup, in ROS 2 parameter-file format.
# Every value shown is what the commands use; a file may set only some of them.
# Where a value is not the paper's, its comment says so, and how it was chosen.

simulator:
  ros__parameters:
    rate_hz: 60.0
    uav:
      mass_kg: 1.0
      inertia: [0.012, 0.012, 0.02]
      thrust_to_weight: 2.5      # hover throttle = 0.4
      max_tilt_deg: 40.0         # angle mode: aileron/elevator set roll/pitch
      max_yaw_rate_deg_s: 200.0  # rudder sets the yaw rate
      attitude_kp: 90.0
      attitude_kd: 16.0
      yaw_rate_kp: 12.0
      drag_linear: 0.2
      drag_quadratic: 0.04
      radius_m: 0.2
    camera:
      width: 320
      height: 180
      fx: 160.0
      fy: 160.0
      cx: 160.0
      cy: 90.0
      mount_position: [0.1, 0.0, 0.05]
      mount_pitch_deg: 8.0       # racing cameras look up
    waypoints:
      first_m: 4.0               # along the racing line through the gates
      spacing_m: 4.0
    uav_max_deviation_m: 12.0    # further from the racing line is lost (terminal)
    uav_ceiling_m: 25.0

evaluator:
  ros__parameters:
    car_checkpoint_timeout_s: 15.0
    uav_gate_timeout_s: 10.0     # paper: reset at the next gate after 10 s
    uav_laps: 2                  # paper: two laps
    gate_capture_sizes: 3.0      # a gate-plane crossing this many sizes away does not count
    trajectory_stride: 2


# OIL and the baselines (`oil train`, and the supervisor node of the ROS 2 graph).
supervisor:
  ros__parameters:
    max_env_steps: 800000        # paper: train to convergence or at most 800k steps
    oil:
      rollout_steps: 225          # N (paper: UAV 200). Chosen by `oil tune` on validation tracks (docs/oil-claim.md)
      act_steps: 60              # J
      max_rehearsals: 5          # I (paper: 50). Chosen by `oil tune` on validation tracks, never the
                                 # test tracks (docs/oil-claim.md)
      eps_fraction: 0.1          # eps = -0.1 |V(t*)| with several teachers, 0 with one
      updates_per_rehearsal: 100 # Adam updates on D after each rehearse rollout
      missed_gate_terminal: true # a gate flown past outside its opening ends a training rollout with the
                                 # penalty, as a crash does (the paper's S_end); the protocol is unchanged
    train:                       # control MLP {64, 32, 16}
      learning_rate: 0.0001      # paper: Adam, 1e-4
      batch_size: 64
      dropout: 0.0               # paper: 0.5 on the second layer; with it the MLP cannot imitate even one UAV
                                 # teacher through the gates (DAgger from teacher1: 61% of the validation gates,
                                 # 100% without). Every imitation learner (BC, DAgger, OIL) trains without it
      seed: 0
    reward:
      alpha: 0.05                # car only: zeta / (alpha * sum e + 1) (paper: 0.5)
      uav_alpha: 0.3             # UAV: sum v_f / (uav_alpha * sum e + 1), e the distance to the racing line
                                 # (paper: the plain sum of forward speed, uav_alpha 0; chosen by `oil tune`)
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

# Five imperfect PID teachers: yaw to waypoint `lookahead`, bank against the
# first waypoint's lateral offset, throttle for height, pitch for speed.
teacher_1:
  ros__parameters:
    name: teacher1
    character: precise and slow - gentle speeds, tight tracking of the line
    lookahead: 1
    yaw_kp: 1.6
    yaw_kd: 0.1
    lateral_kp: 0.18
    lateral_kd: 0.08
    altitude_kp: 0.25
    altitude_ki: 0.05
    altitude_kd: 0.12
    hover_throttle: 0.4
    cruise_speed: 7.0
    corner_accel: 4.0
    min_speed: 3.0
    speed_kp: 0.1
    max_elevator: 0.35
teacher_2:
  ros__parameters:
    name: teacher2
    character: reckless - tilts far forward, fast, runs wide in turns and clips gates
    lookahead: 2
    yaw_kp: 1.3
    yaw_kd: 0.05
    lateral_kp: 0.12
    lateral_kd: 0.05
    altitude_kp: 0.2
    altitude_ki: 0.0
    altitude_kd: 0.08
    hover_throttle: 0.4
    cruise_speed: 15.0
    corner_accel: 10.0
    min_speed: 8.0
    speed_kp: 0.12
    max_elevator: 0.9
teacher_3:
  ros__parameters:
    name: teacher3
    character: balanced - brisk on straights, slows for turns
    lookahead: 1
    yaw_kp: 1.5
    yaw_kd: 0.1
    lateral_kp: 0.15
    lateral_kd: 0.07
    altitude_kp: 0.22
    altitude_ki: 0.05
    altitude_kd: 0.1
    hover_throttle: 0.4
    cruise_speed: 11.0
    corner_accel: 7.0
    min_speed: 4.0
    speed_kp: 0.1
    max_elevator: 0.6
teacher_4:
  ros__parameters:
    name: teacher4
    character: fast on straights, loose height control, sinks into gate frames
    lookahead: 2
    yaw_kp: 1.4
    yaw_kd: 0.08
    lateral_kp: 0.12
    lateral_kd: 0.05
    altitude_kp: 0.15
    altitude_ki: 0.0
    altitude_kd: 0.07
    hover_throttle: 0.4
    cruise_speed: 13.0
    corner_accel: 9.0
    min_speed: 5.0
    speed_kp: 0.1
    max_elevator: 0.75
teacher_5:
  ros__parameters:
    name: teacher5
    character: twitchy - high yaw gain without damping, overshoots every turn
    lookahead: 1
    yaw_kp: 2.6
    yaw_kd: 0.0
    lateral_kp: 0.2
    lateral_kd: 0.06
    altitude_kp: 0.3
    altitude_ki: 0.0
    altitude_kd: 0.05
    hover_throttle: 0.4
    cruise_speed: 9.0
    corner_accel: 6.0
    min_speed: 5.0
    speed_kp: 0.14
    max_elevator: 0.6
