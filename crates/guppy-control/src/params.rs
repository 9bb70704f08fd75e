//! The chassis controller's parameters: the seed's `chassis_controller_params_` struct and
//! its validation.
//!
//! Frames and units: body `base_link` FLU (X forward, Y left, Z up), origin at the centre of
//! mass; wrench axes ordered `[Fx, Fy, Fz, Tx, Ty, Tz]` (N, N m); SI units except motor angles,
//! which the params file gives in degrees.
//!
//! Every parameter is declared once, in [`table::CONTROLLER`] (name, type, unit, default,
//! limits and rule, runtime-settable or not, description, and the field it fills): the name
//! constants ([`names`]), the defaults [`ChassisControllerParams::new`] fills in and the value
//! checks of [`ChassisControllerParams::validate`] come from it, and so do the configuration
//! crate's reader and writer, the node's parameter descriptors and the docs' table. This
//! module knows no file format and no ROS parameter map (reading those is the configuration
//! crate's job); errors name what is wrong with list indices in the params-file layout
//! (matrices row-major, motor poses 5 per motor). The motor geometry and both bound lists
//! have no default; every other field's default is documented on it.
//!
//! [`ChassisControllerParams::validate`] returns warnings for what looks wrong but is usable
//! (wrench directions the motors cannot produce, a centre of buoyancy below the centre of
//! mass). No I/O, no logging here.

mod error;
pub mod limits;
pub mod spec;
pub mod table;
mod validate;

pub use table::names;

use nalgebra::{DVector, Dim, Matrix, Matrix6, Matrix6xX, RawStorage, Vector3, Vector6};

pub use error::{PSD_TOLERANCE, ParamError, ParamWarning, SYMMETRY_TOLERANCE};
pub use validate::{HESSIAN_PD_TOLERANCE, RANK_TOLERANCE, check_length, dt_us_in_range};

use crate::geometry::{MotorPose, motor_coefficients};
pub use crate::thruster::ThrusterModel;

/// Default `water_density`, kg/m^3 (fresh water; the seed's default).
pub const DEFAULT_WATER_DENSITY: f64 = 1000.0;
/// Default `qp_epsilon` (the seed's default; unused by the exact allocator).
pub const DEFAULT_QP_EPSILON: f64 = 1e-2;
/// Default `thrust_regularization`: the lambda of H = A^T W A + lambda I (the seed's 0.1).
pub const DEFAULT_THRUST_REGULARIZATION: f64 = 0.1;
/// Default `dt_us`: 1000 us, a 1 kHz control loop.
pub const DEFAULT_DT_US: u32 = 1000;
/// Largest accepted `dt_us`: 1 s, a 1 Hz loop. Anything slower is surely a unit mistake.
pub const MAX_DT_US: u32 = 1_000_000;
/// Default `gravity`: standard gravity, m/s^2.
pub const DEFAULT_GRAVITY: f64 = 9.80665;
/// Default `supply_voltage`: 16 V, a 4S lithium battery at its nominal charge.
pub const DEFAULT_SUPPLY_VOLTAGE: f64 = 16.0;
/// Default `velocity_integral_limit` and `pose_integral_limit`: 50 N on the linear axes,
/// 10 N m on the angular ones.
pub const DEFAULT_INTEGRAL_LIMIT: [f64; 6] = [50.0, 50.0, 50.0, 10.0, 10.0, 10.0];
/// Default `derivative_filter_s`: 20 ms, one period of 50 Hz odometry.
pub const DEFAULT_DERIVATIVE_FILTER_S: f64 = 0.02;
/// Default `hold_capture_speed`: 2 cm/s and 0.02 rad/s (about 1 deg/s).
pub const DEFAULT_HOLD_CAPTURE_SPEED: [f64; 6] = [0.02, 0.02, 0.02, 0.02, 0.02, 0.02];
/// Default `hold_capture_timeout_s`.
pub const DEFAULT_HOLD_CAPTURE_TIMEOUT_S: f64 = 3.0;
/// Default `restoring_torque_fraction`: the whole modelled torque, as the original did.
pub const DEFAULT_RESTORING_TORQUE_FRACTION: f64 = 1.0;

/// Gains of one PID loop, read from a `[P, I, D]` list. Units depend on the loop: for the
/// velocity loops the output is a force (N) or torque (N m) per m/s or rad/s of error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// Proportional gain.
    pub p: f64,
    /// Integral gain (per second of accumulated error).
    pub i: f64,
    /// Derivative gain (seconds times the proportional unit).
    pub d: f64,
}

impl PidGains {
    /// Gains from P, I and D.
    pub const fn new(p: f64, i: f64, d: f64) -> Self {
        Self { p, i, d }
    }

    /// `[P, I, D]`, the params-file layout.
    pub const fn to_array(self) -> [f64; 3] {
        [self.p, self.i, self.d]
    }
}

impl Default for PidGains {
    /// The seed's default `{1, 0, 0}`: proportional only, gain 1.
    fn default() -> Self {
        Self::new(1.0, 0.0, 0.0)
    }
}

/// Everything the chassis controller is configured with: the seed's `chassis_controller_params_`
/// (same field names) plus the motor poses, the allocation regularisation and the loop period.
///
/// Build it with [`Self::new`] / [`Self::from_motor_poses`] (or read it from a parameter
/// map in the configuration crate) and then call [`Self::validate`].
#[derive(Clone, Debug, PartialEq)]
pub struct ChassisControllerParams {
    /// 6 x N motor coefficient matrix A: row = body wrench axis `[Fx, Fy, Fz, Tx, Ty, Tz]`,
    /// column j = the wrench (N, N m, body FLU, about the centre of mass) of 1 N of thrust on
    /// motor j. Required: given as `motor_coefficients` (6 x N row-major) or computed from
    /// `motor_positions`.
    pub motor_coefficients: Matrix6xX<f64>,
    /// Lower thrust bound of each motor, N (negative = reverse thrust). Required, N entries.
    pub motor_lower_bounds: DVector<f64>,
    /// Upper thrust bound of each motor, N. Required, N entries, each >= its lower bound
    /// (equal fixes the motor at that thrust).
    pub motor_upper_bounds: DVector<f64>,
    /// 6 x 6 weight matrix W of the allocation objective |A x - s|^2_W over
    /// `[Fx, Fy, Fz, Tx, Ty, Tz]`: symmetric positive semi-definite, usually diagonal.
    /// Default: identity.
    pub axis_weight_matrix: Matrix6<f64>,
    /// PID gains of the linear velocity loop (body frame, all three axes): N per m/s.
    /// Default `{1, 0, 0}`.
    pub pid_gains_vel_linear: PidGains,
    /// PID gains of the angular velocity loop (body frame, all three axes): N m per rad/s.
    /// Default `{1, 0, 0}`.
    pub pid_gains_vel_angular: PidGains,
    /// PID gains of the position-hold loop (station keeping): N per m of position error.
    /// Default `{1, 0, 0}`.
    pub pid_gains_pose_linear: PidGains,
    /// PID gains of the orientation-hold loop (station keeping): N m per rad of attitude error.
    /// Default `{1, 0, 0}`.
    pub pid_gains_pose_angular: PidGains,
    /// Per axis `[x, y, z, roll, pitch, yaw]`: the commanded body velocity magnitude (m/s for
    /// the first three, rad/s for the last three) under which the axis is held in place by the
    /// pose loop. Each >= 0. Default: zeros.
    pub pose_lock_deadband: Vector6<f64>,
    /// Drag coefficient per axis `[Fx, Fy, Fz, Tx, Ty, Tz]` (dimensionless), used by the drag
    /// feed-forward 1/2 rho C A v|v|. Each >= 0; 0 disables the feed-forward on that axis.
    /// Default: zeros.
    pub drag_coefficients: Vector6<f64>,
    /// Drag area per axis: m^2 for the linear axes; for the angular axes an effective figure
    /// such that 1/2 rho C A w|w| is a torque in N m. Each >= 0. Default: ones.
    pub drag_areas: Vector6<f64>,
    /// 6 x 6 drag effect matrix: column = axis whose drag causes an effect, row = axis where it
    /// appears (e.g. entry (5, 0) = 0.2 turns forward drag into yaw torque). The predicted drag
    /// wrench is this matrix times the per-axis drag vector. Default: identity.
    pub drag_effect_matrix: Matrix6<f64>,
    /// Water density, kg/m^3, >= 0. Default 1000 (fresh water).
    pub water_density: f64,
    /// Displaced volume of the vehicle, m^3, >= 0 (buoyancy = rho g V). Default 0 (no
    /// buoyancy compensation).
    pub robot_volume: f64,
    /// Vehicle mass, kg, >= 0 (weight = m g). Default 0 (no weight compensation).
    pub robot_mass: f64,
    /// Centre of buoyancy relative to the centre of mass, m, body FLU. A self-righting vehicle
    /// has z > 0 (buoyancy acts above the centre of mass). Default `[0, 0, 0]`.
    pub center_of_buoyancy: Vector3<f64>,
    /// The original QP solver's convergence tolerance. Accepted so the team's files load, but
    /// unused: the allocator here is exact (solved to round-off). Default 1e-2 (the seed's).
    pub qp_epsilon: f64,
    /// Motor poses when the geometry came from `motor_positions` (x, y, z in m, body FLU;
    /// phi, theta in degrees); `None` when `motor_coefficients` was given directly.
    /// When set, `motor_coefficients` must be the matrix computed from them.
    pub motor_poses: Option<Vec<MotorPose>>,
    /// lambda of the allocation Hessian H = A^T W A + lambda I, N^-2 relative to W's units:
    /// keeps opposed thrusters from fighting, at the cost of a small bias in the delivered
    /// wrench. >= 0, and H must be positive definite. Default 0.1 (the seed's).
    pub thrust_regularization: f64,
    /// Control period, microseconds: the loop runs at 1e6 / dt_us Hz. 1 to [`MAX_DT_US`].
    /// Default 1000 (1 kHz).
    pub dt_us: u32,
    /// Gravitational acceleration, m/s^2, > 0. Default 9.80665.
    pub gravity: f64,
    /// Supply voltage of the thrusters, V: picks the T200 curve (interpolated between Blue
    /// Robotics' measurements at 10 to 20 V, the range accepted with the `t200` model).
    /// Default 16.
    pub supply_voltage: f64,
    /// How thrust becomes throttle: `t200` (the measured curve, default) or `linear` (the
    /// original's F / |bound|).
    pub thruster_model: ThrusterModel,
    /// Motors held at 0 N (indices 0 to N-1), e.g. a failed thruster; the allocator uses the
    /// others. Default: none.
    pub disabled_motors: Vec<usize>,
    /// Largest magnitude of each velocity PID's integral term `[Fx..Tz]`, N and N m, >= 0.
    /// Default `[50, 50, 50, 10, 10, 10]`.
    pub velocity_integral_limit: Vector6<f64>,
    /// Largest magnitude of each pose PID's integral term `[x..yaw]`, N and N m, >= 0.
    /// Default `[50, 50, 50, 10, 10, 10]`.
    pub pose_integral_limit: Vector6<f64>,
    /// Time constant of the first-order filter on every PID's derivative, s, >= 0 (0 = none).
    /// Default 0.02.
    pub derivative_filter_s: f64,
    /// Command shaping ([`crate::shaping`]): the velocity reference of a tracking axis
    /// `[x..yaw]` changes by at most this much per second, m/s^2 and rad/s^2, >= 0. 0 (the
    /// default) derives it where `total_mass_inertia` is given:
    /// [`crate::shaping::DERIVED_WRENCH_FRACTION`] of the largest pure wrench along the axis
    /// over the total mass or inertia; with neither, the axis follows the command at once.
    pub velocity_acceleration_limit: Vector6<f64>,
    /// The rate of change of that rate per axis, m/s^3 and rad/s^3, >= 0. 0 (the default)
    /// derives it from the acceleration limit: that limit reached in
    /// [`crate::shaping::DERIVED_RAMP_S`].
    pub velocity_jerk_limit: Vector6<f64>,
    /// Total mass (kg) and moments of inertia (kg m^2) per axis `[x..yaw]`, rigid body plus
    /// added mass, >= 0: the acceleration feed-forward is this times the shaped reference's
    /// rate of change (0 = unknown: no feed-forward and no derived shaping on that axis).
    /// Default 0.
    pub total_mass_inertia: Vector6<f64>,
    /// Per axis, the speed (m/s, rad/s) under which a released axis is at rest and captures its
    /// hold target there. Each > 0. Default 0.02 on every axis.
    pub hold_capture_speed: Vector6<f64>,
    /// Longest a released axis waits to come to rest before capturing its target anyway, s,
    /// >= 0. Default 3.
    pub hold_capture_timeout_s: f64,
    /// Fraction of the modelled buoyancy torque (`center_of_buoyancy` x buoyancy) that the
    /// restoring feed-forward cancels, in [0, 1]; the force is always cancelled whole. Below 1
    /// the vehicle keeps part of its own righting moment: cancelling more than the real one
    /// (a centre of buoyancy lower, or a vehicle lighter, than the file says) would make the
    /// attitude unstable without the pose loop. Default 1.
    pub restoring_torque_fraction: f64,
    /// Per axis, the largest pose error (m, rad, body axes) the pose PID acts on; a larger
    /// error counts as this much, so a vehicle pushed or carried far from its hold target (a
    /// locked axis while the others manoeuvre at full thrust, a long odometry loss) returns
    /// with a bounded force instead of one that takes every thruster from the other axes. The
    /// target itself stays. 0 = no limit. Default 0 on every axis.
    pub pose_error_limit: Vector6<f64>,
}

impl ChassisControllerParams {
    /// Parameters with the given geometry and bounds (N, one per column of
    /// `motor_coefficients`) and every other field at its default. Not validated: call
    /// [`Self::validate`].
    pub fn new(
        motor_coefficients: Matrix6xX<f64>,
        motor_lower_bounds: DVector<f64>,
        motor_upper_bounds: DVector<f64>,
    ) -> Self {
        // Neutral values, then each table entry's default: the defaults live in the table.
        let mut params = Self {
            motor_coefficients,
            motor_lower_bounds,
            motor_upper_bounds,
            axis_weight_matrix: Matrix6::zeros(),
            pid_gains_vel_linear: PidGains::new(0.0, 0.0, 0.0),
            pid_gains_vel_angular: PidGains::new(0.0, 0.0, 0.0),
            pid_gains_pose_linear: PidGains::new(0.0, 0.0, 0.0),
            pid_gains_pose_angular: PidGains::new(0.0, 0.0, 0.0),
            pose_lock_deadband: Vector6::zeros(),
            drag_coefficients: Vector6::zeros(),
            drag_areas: Vector6::zeros(),
            drag_effect_matrix: Matrix6::zeros(),
            water_density: 0.0,
            robot_volume: 0.0,
            robot_mass: 0.0,
            center_of_buoyancy: Vector3::zeros(),
            qp_epsilon: 0.0,
            motor_poses: None,
            thrust_regularization: 0.0,
            dt_us: DEFAULT_DT_US,
            gravity: 0.0,
            supply_voltage: 0.0,
            thruster_model: ThrusterModel::T200,
            disabled_motors: Vec::new(),
            velocity_integral_limit: Vector6::zeros(),
            pose_integral_limit: Vector6::zeros(),
            derivative_filter_s: 0.0,
            velocity_acceleration_limit: Vector6::zeros(),
            velocity_jerk_limit: Vector6::zeros(),
            total_mass_inertia: Vector6::zeros(),
            hold_capture_speed: Vector6::zeros(),
            hold_capture_timeout_s: 0.0,
            restoring_torque_fraction: 0.0,
            pose_error_limit: Vector6::zeros(),
        };
        for spec in table::CONTROLLER {
            spec.reset(&mut params);
        }
        params
    }

    /// Like [`Self::new`], with the coefficients computed from motor poses (kept in
    /// `motor_poses`). Not validated.
    pub fn from_motor_poses(
        poses: Vec<MotorPose>,
        motor_lower_bounds: DVector<f64>,
        motor_upper_bounds: DVector<f64>,
    ) -> Self {
        let mut params = Self::new(
            motor_coefficients(&poses),
            motor_lower_bounds,
            motor_upper_bounds,
        );
        params.motor_poses = Some(poses);
        params
    }

    /// Number of motors N (columns of `motor_coefficients`).
    pub fn motor_count(&self) -> usize {
        self.motor_coefficients.ncols()
    }

    /// Control loop rate, Hz (1e6 / dt_us).
    pub fn loop_rate_hz(&self) -> f64 {
        1e6 / f64::from(self.dt_us)
    }

    /// The four PID gain sets with their parameter names.
    pub fn pid_gains(&self) -> [(&'static str, PidGains); 4] {
        [
            (names::PID_GAINS_VEL_LINEAR, self.pid_gains_vel_linear),
            (names::PID_GAINS_VEL_ANGULAR, self.pid_gains_vel_angular),
            (names::PID_GAINS_POSE_LINEAR, self.pid_gains_pose_linear),
            (names::PID_GAINS_POSE_ANGULAR, self.pid_gains_pose_angular),
        ]
    }
}

/// Motor poses as the flat `motor_positions` list, 5 numbers per motor.
pub fn flatten_poses(poses: &[MotorPose]) -> Vec<f64> {
    poses.iter().flat_map(MotorPose::to_row).collect()
}

/// Entries of a matrix in row-major order (the params-file layout).
pub fn row_major<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    matrix: &Matrix<f64, R, C, S>,
) -> Vec<f64> {
    let (rows, cols) = matrix.shape();
    (0..rows)
        .flat_map(|row| (0..cols).map(move |col| matrix[(row, col)]))
        .collect()
}
