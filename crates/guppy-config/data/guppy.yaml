# Guppy (Palouse RoboSub): parameters of the control_chassis node, ROS 2 params format.
#
# Frames and units: body frame base_link is FLU (x forward, y left, z up), origin at the centre
# of mass; wrench axes are ordered Fx, Fy, Fz, Tx, Ty, Tz (N, N m). SI units everywhere except
# the motor angles, which are in degrees. Matrices are flattened row-major.
#
# The figures are those of the team's newest controller_params.yaml, in the same flat-list
# layout, with one deliberate change: the sign of center_of_buoyancy (see there).
# thrust_regularization and dt_us are new here.
control_chassis:
  ros__parameters:
    # Motor poses, flattened 5 x 8: x, y, z (m, from the centre of mass, FLU), phi, theta (deg).
    # phi is the elevation of the positive-thrust direction above the x-y plane, theta its
    # azimuth from +x toward +y: d = (cos phi cos theta, cos phi sin theta, sin phi).
    motor_positions: [
       0.2789,  0.2461, -0.0191,   0.0,  -45.0,  # m0 front-left horizontal
       0.2789, -0.2461, -0.0191,   0.0,   45.0,  # m1 front-right horizontal
      -0.2789, -0.2461, -0.0191,   0.0,  135.0,  # m2 rear-right horizontal
      -0.2789,  0.2461, -0.0191,   0.0, -135.0,  # m3 rear-left horizontal
       0.290,   0.0,    -0.0243, -90.0,    0.0,  # m4 front vertical (positive thrust along -z)
       0.0,    -0.2649, -0.0243, -90.0,    0.0,  # m5 right vertical
      -0.290,   0.0,    -0.0243, -90.0,    0.0,  # m6 rear vertical
       0.0,     0.2649, -0.0243, -90.0,    0.0   # m7 left vertical
    ]

    # Thrust bounds per motor, N: Blue Robotics T200 at 20 V (config/t200_performance.csv).
    # Reverse: the data's -5.0356 kgf at 1100 us = -49.382 N (the team's file rounds it to
    # -5.04 kgf = -49.42552 N, 0.04 N more than the thruster gives). Forward: the team's
    # 6.55 kgf = 64.23356 N near 1892 us, a little short of the 65.9 N at 1900 us.
    motor_lower_bounds: [-49.382, -49.382, -49.382, -49.382,
                         -49.382, -49.382, -49.382, -49.382]
    motor_upper_bounds: [64.23356, 64.23356, 64.23356, 64.23356,
                         64.23356, 64.23356, 64.23356, 64.23356]

    # Allocation weights W over Fx, Fy, Fz, Tx, Ty, Tz (6 x 6, row-major): identity.
    axis_weight_matrix: [
      1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
      0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
      0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
      0.0, 0.0, 0.0, 16.0, 0.0, 0.0,
      0.0, 0.0, 0.0, 0.0, 16.0, 0.0,
      0.0, 0.0, 0.0, 0.0, 0.0, 16.0
    ]
    # The torque weights are 16 = 1 / (0.25 m)^2: a torque counts like the force that makes it
    # at a quarter-metre lever arm. With identity weights lambda would let only 58 % of a roll
    # torque and 63 % of a pitch torque through (guppy check); with these, 96 % and more.
    # lambda of the allocation Hessian H = A^T W A + lambda I (the seed's 0.1): stops opposed
    # thrusters from fighting, at the price of delivering slightly less than the asked wrench.
    thrust_regularization: 0.1

    # PID gains [P, I, D], chosen for robustness: every scenario passes on
    # config/sim/guppy.yaml and on 99 of the 100 models of `guppy sim --robust 100`
    # (docs/simulator.md, the before/after table; searched with `guppy sim --robust N --tune`
    # and by hand on the failures it left). The team's file had
    # velocity P 20000 / 1000 and pose [300, 0, 12] / [100, 0, 10], which oscillate against the
    # simulated thruster lag and sensor latency. Velocity loops: time constant about
    # (mass + added mass) / P = 54 kg / 400 = 0.14 s; the D term is phase lead against the
    # thruster lag and the odometry's delay; the integral is strong because the shaped
    # reference (below) no longer winds it up. Pose loops: the velocity loop's P and D are
    # their damping. `guppy check` prints the margins.
    pid_gains_vel_linear: [400.0, 900.0, 50.0]   # N per m/s of body velocity error
    pid_gains_vel_angular: [8.0, 12.0, 1.0]      # N m per rad/s
    pid_gains_pose_linear: [500.0, 300.0, 0.0]   # N per m of position error (station keeping)
    pid_gains_pose_angular: [16.0, 8.0, 0.0]     # N m per rad of attitude error

    # Per axis x, y, z, roll, pitch, yaw: a commanded speed below this (m/s, rad/s) holds the
    # axis in place with the pose loop.
    pose_lock_deadband: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    # The pose PID acts on at most this error per axis (m, rad; 0 = no limit): a held axis
    # that a manoeuvre at full thrust or a long odometry loss carried far away comes back with
    # at most P x 1 m + the integral limit, not with every thruster taken from the other axes.
    pose_error_limit: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]

    # Drag feed-forward 1/2 rho Cd A v|v| on the linear axes. No drag data are published for
    # the vehicle, so Cd x A is set to about 35 % of the simulated vehicle's (estimated)
    # quadratic damping, on purpose well below it: a feed-forward above the drag pushes a
    # vehicle with half the estimated damping into overshoot, the integral takes the rest.
    # Measure it on the real vehicle (drive at a constant speed and read the velocity
    # integral). None on the rotations.
    drag_coefficients: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]   # dimensionless, per axis
    drag_areas: [0.2, 0.3, 0.275, 1.0, 1.0, 1.0]        # m^2 (effective figures for rotation)
    # Column = axis whose drag causes an effect, row = axis where it appears: identity.
    drag_effect_matrix: [
      1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
      0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
      0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
      0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
      0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
      0.0, 0.0, 0.0, 0.0, 0.0, 1.0
    ]

    # Restoring forces: buoyancy 1000 * 9.81 * 0.03963 = 388.8 N against a weight of 343.4 N,
    # about 45 N net upward: the vehicle is strongly positively buoyant.
    water_density: 1000.0   # kg/m^3, fresh water
    robot_volume: 0.03963   # m^3, displaced
    robot_mass: 35.0        # kg
    # Centre of buoyancy from the centre of mass, m, FLU. The team's file says [0, 0, -0.08],
    # which only works together with the sign flips in the original's torque rows. With z up,
    # a vehicle that rights itself has its centre of buoyancy ABOVE its centre of mass, so the
    # same 8 cm is +0.08 here.
    center_of_buoyancy: [0.0, 0.0, 0.08]
    # Fraction of the buoyancy torque above cancelled by the thrusters (the force is cancelled
    # whole). Half: the vehicle keeps half its own righting moment, so a centre of buoyancy
    # lower than estimated or a lighter vehicle does not turn the compensation into a capsizing
    # torque; the pose loop's integral holds a commanded tilt against the rest
    # (docs/control-law.md, Restoring compensation).
    restoring_torque_fraction: 0.5

    # The original QP solver's tolerance: accepted, unused (the allocator here is exact).
    qp_epsilon: 0.001

    # Control period, microseconds: 1000 us = a 1 kHz loop.
    dt_us: 1000

    # Thrusters: supply voltage (V) picking the T200 curve, and the thrust -> throttle model
    # (t200: the measured curve; linear: the original's thrust / |bound|).
    supply_voltage: 20.0
    thruster_model: "t200"
    # Motors to hold at 0 N (e.g. a failed thruster), by index.
    disabled_motors: []

    # PID details: integral limits per axis (N, N m), derivative filter time constant (s).
    velocity_integral_limit: [150.0, 150.0, 150.0, 20.0, 20.0, 20.0]
    pose_integral_limit: [150.0, 150.0, 150.0, 20.0, 20.0, 20.0]
    # 40 ms: two odometry periods. With 20 ms the D term passed enough of the odometry's noise
    # to saturate the allocation in 0.6 % of a calm hold's samples; 40 ms costs 6-7 deg of phase
    # margin in x and y (guppy check) and passes more of the robustness set (docs/simulator.md).
    derivative_filter_s: 0.04
    # Command shaping (docs/control-law.md): a tracking axis follows the command through these
    # acceleration (m/s^2, rad/s^2) and jerk (m/s^3, rad/s^3) limits, about a quarter of what
    # the largest pure wrench (guppy check) gives the total mass, so the loop keeps authority.
    velocity_acceleration_limit: [0.4, 0.4, 0.4, 0.8, 0.8, 0.8]
    velocity_jerk_limit: [2.0, 2.0, 2.0, 4.0, 4.0, 4.0]
    # Rigid body plus added mass per axis (kg, kg m^2; config/sim/guppy.yaml's mass, inertia
    # and added-mass estimates): the acceleration feed-forward is this times the shaped
    # reference's rate of change.
    total_mass_inertia: [53.8, 56.1, 90.2, 1.54, 1.41, 1.68]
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
