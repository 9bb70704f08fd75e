# A BlueROV2-Heavy-like vehicle: parameters of the control_chassis node, ROS 2 params format.
#
# "Like": the figures are the published ones of von Benzon et al., "An Open-Source Benchmark
# Simulator: Control of a BlueROV2 Underwater Robot", J. Mar. Sci. Eng. 2022, 10(12):1898
# (Table A1, doi:10.3390/jmse10121898), but the thruster angles follow
# Guppy's diagonal pattern and the bounds are about those of the allocation benchmark
# (docs/performance.md, the solver comparison), not a measured vehicle.
#
# Frames: the paper uses NED / FRD; everything here is converted to ROS FLU (x forward, y left,
# z up; negate y and z). Origin at the centre of mass. Units SI, motor angles in degrees,
# matrices flattened row-major, wrench axes Fx, Fy, Fz, Tx, Ty, Tz.
control_chassis:
  ros__parameters:
    # Motor poses, flattened 5 x 8: x, y, z (m, FLU), phi, theta (deg); phi = elevation of the
    # positive-thrust direction above the x-y plane, theta = azimuth from +x toward +y.
    # Horizontals at (+-0.156, +-0.111, 0.085) FRD = z -0.085 FLU (below the centre of mass),
    # at 45 degrees like Guppy's m0..m3; verticals at (+-0.12, +-0.218, 0), thrusting up.
    motor_positions: [
       0.156,  0.111, -0.085,  0.0,  -45.0,  # m0 front-left horizontal
       0.156, -0.111, -0.085,  0.0,   45.0,  # m1 front-right horizontal
      -0.156, -0.111, -0.085,  0.0,  135.0,  # m2 rear-right horizontal
      -0.156,  0.111, -0.085,  0.0, -135.0,  # m3 rear-left horizontal
       0.12,   0.218,  0.0,   90.0,    0.0,  # m4 front-left vertical (positive thrust along +z)
       0.12,  -0.218,  0.0,   90.0,    0.0,  # m5 front-right vertical
      -0.12,  -0.218,  0.0,   90.0,    0.0,  # m6 rear-right vertical
      -0.12,   0.218,  0.0,   90.0,    0.0   # m7 rear-left vertical
    ]

    # Thrust bounds per motor, N: about the allocation benchmark's -40 / +50, kept inside what
    # a T200 delivers at the 16 V supply below (51.5 / -39.9 N).
    motor_lower_bounds: [-39.0, -39.0, -39.0, -39.0, -39.0, -39.0, -39.0, -39.0]
    motor_upper_bounds: [50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0]

    # Allocation weights W over Fx, Fy, Fz, Tx, Ty, Tz (6 x 6, row-major): identity.
    axis_weight_matrix: [
      1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
      0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
      0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
      0.0, 0.0, 0.0, 25.0, 0.0, 0.0,
      0.0, 0.0, 0.0, 0.0, 25.0, 0.0,
      0.0, 0.0, 0.0, 0.0, 0.0, 25.0
    ]
    # Torque weights 25 = 1 / (0.2 m)^2: a torque counts like the force that makes it at a
    # 0.2 m lever arm. With identity weights lambda lets only 37 % of a pitch torque through
    # (guppy check); with these, over 90 %.
    # lambda of H = A^T W A + lambda I.
    thrust_regularization: 0.1

    # PID gains [P, I, D], chosen for robustness: every scenario passes on
    # config/sim/bluerov2_heavy.yaml and on 87 of the 100 models of
    # `guppy sim --vehicle bluerov2-heavy --robust 100` (2026-12-22, the odometry gap in a
    # current the most failed; docs/sensors.md, docs/simulator.md); Guppy's gains
    # scaled by the total mass (x0.37 linear, x0.3 angular), searched with --tune, then the
    # pose loop's linear P and I raised by a quarter against the drift of an odometry dropout in
    # a current. Velocity loops: time constant about (mass + added mass) / P = 20 kg / 110 =
    # 0.18 s; the velocity loop's P damps the pose loops. The pose loops' D (on the measured
    # rate, so only while holding) adds damping for the models with little of their own: it
    # took the hold steps' overshoot under 10 % on every model of the robustness set
    # (docs/sensors.md).
    pid_gains_vel_linear: [110.0, 247.5, 15.0]  # N per m/s
    pid_gains_vel_angular: [2.4, 3.6, 0.3]      # N m per rad/s
    pid_gains_pose_linear: [190.0, 95.0, 30.0]  # N per m
    pid_gains_pose_angular: [5.0, 2.5, 0.8]     # N m per rad

    # Per axis x, y, z, roll, pitch, yaw: commanded speed (m/s, rad/s) below which the axis is
    # held by the pose loop.
    pose_lock_deadband: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    # The pose PID acts on at most this error per axis (m, rad; 0 = no limit): a held axis
    # that a manoeuvre at full thrust or a long odometry loss carried far away comes back with
    # at most P x 1 m + the integral limit, not with every thruster taken from the other axes.
    pose_error_limit: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]

    # Drag feed-forward 1/2 rho Cd A v|v| on the linear axes: Cd x A at about 35 % of the
    # paper's quadratic damping (141, 217, 190 N s^2/m^2), on purpose well below it (a vehicle
    # with half that damping must not be pushed into overshoot); the integral takes the rest.
    # None on the rotations.
    drag_coefficients: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    drag_areas: [0.1, 0.15, 0.135, 1.0, 1.0, 1.0]
    drag_effect_matrix: [
      1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
      0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
      0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
      0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
      0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
      0.0, 0.0, 0.0, 0.0, 0.0, 1.0
    ]

    # Restoring forces (paper: W = 132.6 N, B = 131.6 N with g = 9.82): nearly neutral,
    # slightly heavy.
    water_density: 1000.0   # kg/m^3
    robot_volume: 0.0134    # m^3
    robot_mass: 13.5        # kg
    # Centre of buoyancy 1 cm above the centre of gravity: (0, 0, -0.01) NED = +0.01 FLU.
    center_of_buoyancy: [0.0, 0.0, 0.01]
    # Fraction of the buoyancy torque above cancelled by the thrusters (the force is cancelled
    # whole). Half: the vehicle keeps half its own righting moment, so a centre of buoyancy
    # lower than estimated or a lighter vehicle does not turn the compensation into a capsizing
    # torque; the pose loop's integral holds a commanded tilt against the rest
    # (docs/control-law.md, Restoring compensation).
    restoring_torque_fraction: 0.5

    # Accepted for compatibility with the original's files, unused (the allocator is exact).
    qp_epsilon: 0.001

    # Control period, microseconds (1 kHz).
    dt_us: 1000

    # Thrusters: supply voltage (V) picking the T200 curve, and the thrust -> throttle model
    # (t200: the measured curve; linear: the original's thrust / |bound|).
    supply_voltage: 16.0
    thruster_model: "t200"
    # Motors to hold at 0 N (e.g. a failed thruster), by index.
    disabled_motors: []

    # PID details: integral limits per axis (N, N m), derivative filter time constant (s).
    # 100 N: 0.3 m/s against a 0.2 m/s current with 1.75 times the estimated damping takes
    # about 75 N (60 N cut the surge steps and the teleop speed there).
    velocity_integral_limit: [100.0, 100.0, 100.0, 6.0, 6.0, 6.0]
    pose_integral_limit: [100.0, 100.0, 100.0, 6.0, 6.0, 6.0]
    derivative_filter_s: 0.02
    # Command shaping (docs/control-law.md): acceleration (m/s^2, rad/s^2) and jerk (m/s^3,
    # rad/s^3) limits of a tracking axis's velocity reference.
    velocity_acceleration_limit: [0.4, 0.4, 0.4, 0.8, 0.8, 0.8]
    velocity_jerk_limit: [2.0, 2.0, 2.0, 4.0, 4.0, 4.0]
    # Rigid body plus added mass per axis (kg, kg m^2; config/sim/bluerov2_heavy.yaml): the
    # acceleration feed-forward is this times the shaped reference's rate of change.
    total_mass_inertia: [19.86, 20.62, 32.18, 0.449, 0.365, 0.592]
    # A released axis captures its hold target where it comes to rest: below these speeds
    # (m/s, rad/s) or after the timeout (s).
    hold_capture_speed: [0.02, 0.02, 0.02, 0.02, 0.02, 0.02]
    hold_capture_timeout_s: 3.0
    gravity: 9.80665   # m/s^2

    # ---- The control_chassis node (guppy node; the controller itself ignores these) ----
    # State until a /state message arrives. DISABLED on the vehicle: nothing thrusts until
    # the state manager publishes HOLDING, NAV, TASK or TELEOP (config/guppy_sim.yaml starts
    # a simulation in HOLDING).
    initial_state: "DISABLED"
    cmd_timeout: 0.5              # s: an older /cmd_vel counts as a zero command (hold)
    odom_timeout: 0.25            # s: older odometry gives zero thrust and ERROR diagnostics
    odom_topic: "/odometry/filtered"
    sim_publish_hz: 100.0         # Hz: /sim/motor_forces/m_i and the wrench topics
    # Thruster board over SocketCAN: one 4-byte frame per motor per round (guppy check prints
    # the bus load: 8 x 100 frames/s is 15 % of 500 kbit/s, worst-case bit stuffing).
    can_interface: "can0"
    can_tx_hz: 100.0              # Hz: the board updates the ESCs at 50 Hz anyway
    can_bitrate: 500000           # bit/s
    can_heartbeat_timeout: 2.0    # s without the board's heartbeat (0x010) disables output
    can_board_state_hz: 10.0      # Hz of the board state frame (0x201)
