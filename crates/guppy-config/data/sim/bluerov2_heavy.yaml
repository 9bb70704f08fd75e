# Simulated BlueROV2 Heavy: the vehicle guppy-sim simulates, ROS 2 params format for the node
# guppy_sim (see crates/guppy-sim/src/config.rs for every parameter).
#
# Figures: von Benzon et al., "An Open-Source Benchmark Simulator: Control of a BlueROV2
# Underwater Robot", J. Mar. Sci. Eng. 2022, 10(12):1898, doi:10.3390/jmse10121898,
# Table A1, with g = 9.82 as in the paper
# (W = 132.6 N, B = 131.6 N: slightly heavy).
#
# Frames: the paper uses NED / FRD; here everything is ROS FLU / ENU. FRD -> FLU is a rotation
# of pi about x (negate y and z): positions change sign in y and z; the diagonal inertia,
# added-mass and damping matrices are unchanged by it (T D T = D for T = diag(1, -1, -1, ...)).
# The paper's r_B = (0, 0, -0.01) NED is 1 cm ABOVE the CG: (0, 0, +0.01) FLU.
#
# Thrusters: the paper's positions converted to FLU; the directions are Guppy's pattern (as in
# config/bluerov2_heavy.yaml, same motor order and poses): horizontals at 45 degrees
# (front-left theta -45, front-right 45, rear-right 135, rear-left -135), verticals thrusting
# up (phi 90). Supply 16 V.
guppy_sim:
  ros__parameters:
    robot_mass: 13.5            # kg
    robot_volume: 0.0134        # m^3
    water_density: 1000.0       # kg/m^3
    gravity: 9.82               # m/s^2, the paper's

    inertia: [0.26, 0.23, 0.37]              # Ixx, Iyy, Izz about the CG, kg m^2
    center_of_gravity: [0.0, 0.0, 0.0]       # m
    center_of_buoyancy: [0.0, 0.0, 0.01]     # m, 1 cm above the CG

    # Fossen's -X_u_dot, -Y_v_dot, -Z_w_dot (kg), -K_p_dot, -M_q_dot, -N_r_dot (kg m^2).
    added_mass: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222]
    # -X_u, -Y_v, -Z_w (N s/m), -K_p, -M_q, -N_r (N m s/rad).
    linear_damping: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0]
    # -X_u|u|, ..., -N_r|r| (N s^2/m^2, N m s^2/rad^2).
    quadratic_damping: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5]

    # Motor poses, 5 per motor: x, y, z (m, FLU), phi, theta (deg), as config/bluerov2_heavy.yaml.
    # Horizontals at (+-0.156, +-0.111, 0.085) FRD = z -0.085 FLU; verticals at
    # (+-0.12, +-0.218, 0).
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

    thrusters:
      supply_voltage_v: 16.0    # V (T200 data: 51.5 N forward, -39.9 N reverse)
      time_constant_s: 0.1      # s
      pwm_rate_hz: 50.0         # Hz
      frame_timeout_s: 0.5      # s

    current:
      velocity_m_s: [0.0, 0.0, 0.0]
      variation_sigma_m_s: [0.0, 0.0, 0.0]
      variation_time_constant_s: 30.0

    odometry:
      rate_hz: 50.0
      latency_s: 0.02
      position_noise_m: [0.01, 0.01, 0.01]
      position_drift_sigma_m: 0.005   # horizontal Gauss-Markov drift: see odometry.rs
      position_drift_time_constant_s: 60.0
      attitude_noise_rad: [0.001745, 0.001745, 0.005236]
      linear_velocity_noise_m_s: [0.01, 0.01, 0.01]
      angular_velocity_noise_rad_s: [0.002, 0.002, 0.002]

    # The IMU, pressure sensor and DVL besides odometry (crates/guppy-sim/src/sensors.rs,
    # docs/sensors.md), each off unless enabled here; the imu-depth and odometry-dropout
    # scenarios switch the IMU and the pressure sensor on whatever this says.
    imu:
      enabled: false
    pressure:
      enabled: false
      surface_z_m: 2.0          # world z of the surface: the vehicle starts 2 m deep
    dvl:
      enabled: false

    physics_rate_hz: 1000
    seed: 0
