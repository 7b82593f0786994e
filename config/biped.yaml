# Parameters of every node of the graph, all in the wildcard section: pass the file to each
# node and override after it,
#   ros2 run biped_garic <node> --ros-args --params-file config/biped.yaml [-p key:=value ...]
# A -p after the file wins over it; a node takes the keys it declares and ignores the others
# (a key no node declares is reported as unknown). A node-name section (`biped_sim:`) in a file
# of your own wins over a plain -p; override its keys with -p biped_sim:key:=value.
# Without the file, each node uses the same defaults (test/test_config.py keeps them equal).
/**:
  ros__parameters:
    # --- every node ---
    scenario: walk              # walk | paper_half_step
    steps: 10                   # steps of the walk scenario
    seed: 0                     # random draws (initial deviations, exploration)
    deviation_max_deg: 0.0      # initial joint deviations, uniform in +/- this [deg]
    slope_sagittal_deg: 0.0     # ground rising along +x [deg]
    slope_frontal_deg: 0.0      # ground rising along +y [deg]
    executor: events            # events (rclpy's experimental EventsExecutor) | single_threaded
    stepping: lockstep          # lockstep | realtime (the simulator's; the mux waits by it)
    contact_threshold_n: 30.0   # a sole counts as loaded above this normal force: the ZMP,
                                # the stance and the tracking law's contacts [N]
    # The nominal gait (cached under ~/.cache/biped_garic, keyed by these values)
    step_length_m: 0.40         # the paper's half-step
    step_time_s: 0.75
    double_support_fraction: 0.2
    swing_clearance_m: 0.05
    com_height_m: 0.88
    # The tracking law (eq. 2): tracking_controller and garic_compensator (posture mode's
    # holding torque) run the same one
    natural_frequency_rad_s: 20.0  # Kp = wn^2, Kv = 2 zeta wn, every joint
    damping_ratio: 1.0
    double_support_natural_frequency_rad_s: 0.0    # both soles loaded (0: the same wn; with
                                                   # the projection it tolerates late commands)
    zmp_feasible_feedback: true    # limit the feedback to keep the model ZMP in the sole
    zmp_margin_m: 0.01             # ... this far inside the sole edges [m]
    zmp_feasible_method: project   # project: nearest feasible feedback; scale: all of it scaled
    landing_clearance_m: 0.01      # planned double support, landing sole unloaded and higher
                                   # than this above the other: stay single (0: always share)
    double_support_share: feasible # nominal: share by the nominal ZMP; feasible: moved as far
                                   # as both feet's CoPs need to stay on their soles while
                                   # both are loaded; distributed: also while one is not,
                                   # never towards it unless it is coming down, and each
                                   # sole kept at a least load (steep frontal slopes)
    double_support_min_load_n: 80.0  # distributed: that least load, where the ZMP allows [N]
    recovery: none                 # stepping: move the next footholds after a push (off for
                                   # the paper's reproduction)
    recovery_step_threshold_m: 0.03  # capture-point error the sole cannot absorb [m]
    recovery_step_timing: true     # stepping: also an earlier touchdown where the foothold is
                                   # out of the legs' reach (false: the nominal's timing)
    # --- biped_sim ---
    physics_dt_s: 0.001
    control_period_s: 0.002
    command_timeout_s: 0.5      # lockstep: wall time to wait for a command [s]
    realtime_hold_s: 0.05       # realtime: the latest command is applied this long [s]
    hold_until_first_command: true
    fallback: hold              # safe fallback: hold (the pose at its start) | damp
    fallback_effort_fraction: 0.3
    solver_iterations: 50       # Bullet's constraint-solver iterations per physics step
    sole_stiffness_n_m: 0.0     # per sole contact point; 0: rigid (Bullet's default contact)
    sole_damping_n_s_m: 0.0     # per sole contact point [N s/m]
    friction: 1.0
    fall_height_m: 0.55
    fall_tilt_deg: 45.0
    initial_state: scenario            # scenario | standing | custom (the initial_* below)
    # custom: exactly these (default: the standing pose on flat ground, at rest)
    initial_joint_positions_rad: [0.0, 0.0, -0.15, 0.3, -0.15, 0.0, 0.0, 0.0, -0.15, 0.3, -0.15,
                                  0.0, 0.0, 0.0, 0.0, -0.3, 0.0, -0.3]   # joint_names order
    initial_joint_velocities_rad_s: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                     0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    initial_base_twist: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # vx vy vz wx wy wz, world axes
    initial_anchor: mid                # mid | left | right
    initial_anchor_xy_m: [0.0, 0.0]
    push_duration_s: 0.1               # how long a push on /biped_sim/push lasts [s, sim time]
    diagnostics_period_s: 1.0
    tf_period_s: 0.02                  # sim time between /tf messages (0: none; needs tf2_msgs)
    gui: false
    # --- torque_mux ---
    garic_wait_s: 0.05           # realtime: wall time P1 waits for its P2 while GARIC is alive
    garic_stale_s: 0.1           # sim time after which GARIC counts as absent
    stamp_horizon_s: 1.0         # P1/P2 stamps further than this from the newest /clock: refused
    p2_limit_fraction: 1.0       # a P2 beyond this fraction of a joint's effort limit: refused
    # --- garic_compensator (control_period_s: the simulator's, above) ---
    compensation: posture          # posture: P2 holds a posture offset; additive: the paper's P2
    rules_file: ''                 # rule base and rates ('' = the mode's: garic_posture.yaml or
                                   # garic_biped.yaml); a bare name = the package's config/
    learning: true
    output_scale: 1.0              # multiplies every consequent label
    weights_in: ''                 # start from this weights file ('' = the rule base)
    weights_out: ''                # save here at shutdown and as below ('' = do not save)
    save_every_trials: 1           # also save every N episodes (0: not on episodes)
    save_period_s: 30.0            # also save every this many wall seconds (0: not on time)
    zmp_error_limit_m: 0.05        # a ZMP error beyond this is a failure (R = -1)
    reinforcement: failure         # failure | continuous
    moment_limit_nm: 40.0          # clip of the moment command per axis [N m]
    posture_damping_n_s: 1000.0    # posture: D of ds/dt = (-M_y, M_x) / D(M) - s / T [N s]
    posture_damping_knee_nm: 3.0   # posture: D(M) = D / (1 + |M| / M_k) [N m]
    posture_time_constant_s: 4.0   # posture: T, the leak back to the nominal posture [s]
    posture_command_filter_s: 0.4  # posture: low-pass of the moment command (two stages) [s]
    posture_shift_limit_m: 0.12    # posture: |pelvis shift| per axis [m]
    posture_joint_offset_limit_deg: 15.0   # posture: |dq0| per joint [deg]
    posture_anti_windup: true      # posture: hold the command while tracking cannot follow it
