# Simulated Guppy (Palouse RoboSub): the vehicle guppy-sim simulates, ROS 2 params format for
# the node guppy_sim (see crates/guppy-sim/src/config.rs for every parameter).
#
# On purpose these are the simulated vehicle's own figures, not the controller's params
# (config/guppy.yaml): the controller must cope with the difference, as on the real vehicle.
# Motor order and poses are the same as there.
#
# Frames: body base_link FLU (x forward, y left, z up), positions from the body origin, which
# is the centre of gravity; world ENU. SI units, motor angles in degrees. Hydrodynamic
# coefficients are positive magnitudes (Fossen's -X_u_dot etc.) over u, v, w, p, q, r.
#
# Real figures (the team's newest controller_params.yaml): mass,
# volume, centre of buoyancy 8 cm above the centre of gravity, motor poses, 20 V supply.
#
# ESTIMATES (no inertia or drag data are published for the vehicle):
# - inertia: the CAD base link's Ixx/Iyy/Izz (12.3 kg: 0.137 / 0.206 / 0.115 kg m^2) scaled by
#   mass to 35 kg (x 35 / 12.3 = 2.846), i.e. assuming the rest of the mass is distributed like
#   the frame. Uncertain by a factor of about 2-3: a uniform box of the vehicle's size would
#   give about three times as much.
# - added mass and damping: the BlueROV2 Heavy figures (von Benzon et al. 2022, Table A1;
#   config/sim/bluerov2_heavy.yaml) scaled by geometric similarity with the volume ratio
#   s = 0.03963 / 0.0134 = 2.957 and the length ratio L = s^(1/3) = 1.4354:
#   added mass (linear) x s, added inertia x s L^2 = L^5;
#   linear damping (linear axes) x L^2, (angular axes) x L^4;
#   quadratic damping (linear axes, force ~ rho C A u^2) x L^2, (angular axes, ~ L^5) x L^5.
#   So the zeros of the BlueROV2 figures (no linear sway, roll or yaw damping) carry over.
guppy_sim:
  ros__parameters:
    robot_mass: 35.0            # kg
    robot_volume: 0.03963       # m^3 -> B = 1000 * 9.81 * 0.03963 = 388.8 N vs W = 343.4 N
    water_density: 1000.0       # kg/m^3, fresh water
    gravity: 9.81               # m/s^2

    inertia: [0.3898, 0.5862, 0.3272]        # Ixx, Iyy, Izz about the CG, kg m^2 (estimate)
    center_of_gravity: [0.0, 0.0, 0.0]       # m, the body origin
    center_of_buoyancy: [0.0, 0.0, 0.08]     # m, 8 cm ABOVE the CG: self-righting

    # u, v, w (kg), p, q, r (kg m^2): BlueROV2 Heavy x s (linear), x L^5 (angular).
    added_mass: [18.81, 21.06, 55.25, 1.152, 0.8226, 1.353]
    # u, v, w (N s/m), p, q, r (N m s/rad): BlueROV2 Heavy x L^2 (linear), x L^4 (angular).
    linear_damping: [28.23, 0.0, 67.99, 0.0, 3.396, 0.0]
    # u, v, w (N s^2/m^2), p, q, r (N m s^2/rad^2): BlueROV2 Heavy x L^2, x L^5.
    quadratic_damping: [290.5, 447.1, 391.5, 7.251, 2.864, 9.140]

    # Motor poses, 5 per motor: x, y, z (m, FLU), phi, theta (deg), as config/guppy.yaml.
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

    thrusters:
      supply_voltage_v: 20.0    # V (T200 data: 65.9 N forward, -49.4 N reverse)
      time_constant_s: 0.1      # s, first-order spin-up lag
      pwm_rate_hz: 50.0         # Hz, the board's PWM update
      frame_timeout_s: 0.5      # s, the board zeroes a motor without a frame this long

    current:
      velocity_m_s: [0.0, 0.0, 0.0]          # world ENU, m/s
      variation_sigma_m_s: [0.0, 0.0, 0.0]   # Gauss-Markov spread per axis, m/s
      variation_time_constant_s: 30.0        # s

    # DVL + pressure sensor + IMU fusion (1-sigma figures; see crates/guppy-sim/src/odometry.rs).
    odometry:
      rate_hz: 50.0
      latency_s: 0.02
      position_noise_m: [0.01, 0.01, 0.01]          # white, world x, y, z
      position_drift_sigma_m: 0.005                 # horizontal Gauss-Markov drift
      position_drift_time_constant_s: 60.0
      attitude_noise_rad: [0.001745, 0.001745, 0.005236]   # roll, pitch 0.1 deg, yaw 0.3 deg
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

    physics_rate_hz: 1000       # RK4 steps per second
    seed: 0
