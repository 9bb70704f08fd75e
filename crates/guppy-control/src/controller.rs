//! The chassis controller: one [`ChassisController::tick`] per control period.
//!
//! A tracking axis follows a shaped reference, not the raw command: the commanded velocity
//! through per-axis acceleration and jerk limits ([`crate::shaping`]), started at the measured
//! velocity when the axis starts tracking. The velocity loop, the drag feed-forward and the
//! acceleration feed-forward all see that reference.
//!
//! The body wrench it asks for is the sum of five terms, each reported on its own
//! (body FLU, `[Fx, Fy, Fz, Tx, Ty, Tz]`, N and N m):
//! - **velocity**: a PID per axis on the reference minus the measured body velocity (linear
//!   gains for x, y, z; angular for roll, pitch, yaw). Axes inside their deadband get a zero
//!   setpoint, so a zero command still resists motion; there the integral holds still (the
//!   pose loop's integral takes the steady disturbances) and is handed over from the pose
//!   loop when the axis starts tracking again;
//! - **acceleration**: `total_mass_inertia` times the reference's rate of change;
//! - **drag**: the feed-forward `E (1/2 rho Cd A v |v|)` at the reference
//!   ([`crate::feedforward::drag_feedforward`]);
//! - **restoring**: minus the gravity and buoyancy wrench at the measured orientation
//!   ([`crate::feedforward::restoring_wrench`]);
//! - **hold**: the station keeper's pose PID on the axes that hold ([`crate::station_keeping`]).
//!
//! The sum goes to the exact allocator ([`crate::allocation`]), whose thrusts become throttles
//! through the thruster model ([`crate::thruster`]). When the allocator saturates, an axis
//! whose wrench the bounds cut (the allocation's saturation loss, of the same sign as the push)
//! stops integrating that way: anti-windup driven by what the thrusters could deliver.
//!
//! Inputs are checked every tick. A non-finite or absurd input (NaN, a quaternion whose norm is
//! far from 1, a dt that is not positive or longer than [`MAX_TICK_DT_S`], speeds or positions
//! beyond any vehicle's) gives zero thrust and a [`Fault`] in the outputs, never a panic. A
//! tick does not allocate.

use crate::MAX_MOTORS;
use crate::allocation::{Allocation, AllocationError, Allocator};
use crate::feedforward::{drag_feedforward, restoring_wrench};
use crate::params::ChassisControllerParams;
use crate::pid::{Pid, PidLimits, Saturation};
use crate::shaping::{Shaper, ShapingLimits};
use crate::sources::Feedback;
use crate::station_keeping::{AxisMode, HoldCommand, Pose, StationKeeper, StationKeepingSettings};
use crate::thruster::{ThrottleMap, ThrusterError};
use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};

/// Longest accepted time step (s). A longer gap means the loop stalled: the PID state would
/// integrate nonsense, so the tick is refused.
pub const MAX_TICK_DT_S: f64 = 0.25;
/// Accepted deviation of the orientation quaternion's norm from 1 (it is then normalised).
pub const QUATERNION_NORM_TOLERANCE: f64 = 0.05;
/// Largest accepted speed, linear (m/s) or angular (rad/s), commanded or measured.
pub const MAX_SPEED: f64 = 100.0;
/// Largest accepted distance of the vehicle from the world origin (m).
pub const MAX_POSITION_M: f64 = 1.0e6;

/// Odometry as `nav_msgs/Odometry` carries it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Odometry {
    /// Position of the body origin in the world frame `odom` (ENU, m).
    pub position: Vector3<f64>,
    /// Orientation world <- body, as received (normalised by the controller).
    pub orientation: Quaternion<f64>,
    /// Body-frame twist `[u, v, w, p, q, r]` (m/s, rad/s).
    pub twist: Vector6<f64>,
}

impl Default for Odometry {
    fn default() -> Self {
        Self {
            position: Vector3::zeros(),
            orientation: Quaternion::identity(),
            twist: Vector6::zeros(),
        }
    }
}

/// Everything one tick reads.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Inputs {
    /// Commanded body twist `[vx, vy, vz, wx, wy, wz]` (m/s, rad/s), as `/cmd_vel` carries it.
    pub command: Vector6<f64>,
    /// The latest odometry.
    pub odometry: Odometry,
    /// Whether the controller may drive the thrusters.
    pub enabled: bool,
    /// A hold-pose request to apply before this tick's control.
    pub hold_command: Option<HoldCommand>,
}

/// Which input was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputField {
    /// The commanded twist.
    Command,
    /// The odometry position.
    Position,
    /// The odometry orientation.
    Orientation,
    /// The odometry twist.
    Twist,
    /// The hold command's pose.
    HoldCommand,
}

impl InputField {
    /// Its name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Command => "command",
            Self::Position => "position",
            Self::Orientation => "orientation",
            Self::Twist => "twist",
            Self::HoldCommand => "hold command",
        }
    }
}

/// Why a tick gave zero thrust instead of control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// An input held NaN or an infinity.
    NonFinite(InputField),
    /// An input was finite but beyond any vehicle's range.
    OutOfRange(InputField),
    /// The orientation quaternion's norm was far from 1.
    QuaternionNorm(f64),
    /// The time step was not positive or longer than [`MAX_TICK_DT_S`] (s).
    TimeStep(f64),
    /// The wrench came out non-finite (gains too large for the inputs); the PIDs were reset.
    NonFiniteWrench,
}

impl core::fmt::Display for Fault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NonFinite(field) => write!(f, "{} is not finite", field.name()),
            Self::OutOfRange(field) => write!(f, "{} is out of range", field.name()),
            Self::QuaternionNorm(norm) => write!(f, "orientation quaternion norm {norm} is not 1"),
            Self::TimeStep(dt) => write!(f, "time step {dt} s is not in (0, {MAX_TICK_DT_S}]"),
            Self::NonFiniteWrench => write!(f, "the wrench came out non-finite"),
        }
    }
}

/// Everything one tick produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    /// The velocity reference each axis followed: the shaped command on tracking axes, zero
    /// on holding ones (m/s, rad/s, body FLU).
    pub reference: Vector6<f64>,
    /// Velocity PID term (N, N m, body FLU).
    pub velocity: Vector6<f64>,
    /// Drag feed-forward term (N, N m, body FLU).
    pub drag: Vector6<f64>,
    /// Restoring-force compensation term (N, N m, body FLU).
    pub restoring: Vector6<f64>,
    /// Acceleration feed-forward: total mass or inertia times the shaped reference's rate of
    /// change (N, N m, body FLU).
    pub acceleration: Vector6<f64>,
    /// Station-keeping term (N, N m, body FLU).
    pub hold: Vector6<f64>,
    /// The desired body wrench: the sum of the five terms (N, N m, body FLU).
    pub wrench: Vector6<f64>,
    /// The allocation: thrusts (N), achieved wrench, residual, saturated motors.
    pub allocation: Allocation,
    throttle: [f64; MAX_MOTORS],
    /// Which axes hold pose.
    pub locked: [bool; 6],
    /// Pose error on the holding axes, body axes (m, rad).
    pub hold_error: Vector6<f64>,
    /// The hold target after this tick.
    pub hold_target: Pose,
    /// Why this tick gave zero thrust, if an input was rejected.
    pub fault: Option<Fault>,
    /// True when the controller drove the thrusters (enabled and no fault).
    pub active: bool,
}

impl Outputs {
    fn idle(motor_count: usize, hold_target: Pose, fault: Option<Fault>) -> Self {
        Self {
            reference: Vector6::zeros(),
            velocity: Vector6::zeros(),
            drag: Vector6::zeros(),
            restoring: Vector6::zeros(),
            acceleration: Vector6::zeros(),
            hold: Vector6::zeros(),
            wrench: Vector6::zeros(),
            allocation: Allocation::idle(motor_count),
            throttle: [0.0; MAX_MOTORS],
            locked: [false; 6],
            hold_error: Vector6::zeros(),
            hold_target,
            fault,
            active: false,
        }
    }

    /// Motor thrusts (N), in motor order.
    pub fn thrust(&self) -> &[f64] {
        self.allocation.thrust()
    }

    /// Motor throttles in [-1, 1], in motor order.
    pub fn throttle(&self) -> &[f64] {
        &self.throttle[..self.allocation.thrust().len()]
    }

    /// The hold target (world pose), when one is in force: the controller drives and at least
    /// one axis holds its pose. On the axes that track a command its part follows the vehicle.
    /// `None` with thrust off (the target is taken afresh when control resumes) or every axis
    /// commanded.
    pub fn hold_target_in_force(&self) -> Option<Pose> {
        (self.active && self.locked.iter().any(|&held| held)).then_some(self.hold_target)
    }
}

/// Why a controller could not be built or reconfigured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControllerError {
    /// The allocation problem is invalid.
    #[error("allocation: {0}")]
    Allocation(#[from] AllocationError),
    /// The thruster model cannot be built.
    #[error("thruster model: {0}")]
    Thruster(#[from] ThrusterError),
    /// A disabled motor index does not exist.
    #[error("disabled_motors names motor {index}, but there are only {count} motors (0..{count})")]
    MotorIndex {
        /// The index given.
        index: usize,
        /// Number of motors.
        count: usize,
    },
}

/// The chassis controller. Build it from validated parameters; call [`Self::tick`] every
/// control period with the measured dt.
#[derive(Clone, Debug)]
pub struct ChassisController {
    params: ChassisControllerParams,
    allocator: Allocator,
    throttle_map: ThrottleMap,
    velocity_limits: [PidLimits; 6],
    keeping: StationKeepingSettings,
    velocity_pids: [Pid; 6],
    shapers: [Shaper; 6],
    shaping: [ShapingLimits; 6],
    keeper: StationKeeper,
    saturation: [Saturation; 6],
    /// Which axes tracked a command last tick.
    was_tracking: [bool; 6],
    /// Which axes held their pose last tick.
    was_holding: [bool; 6],
    /// Per axis, the steady disturbance (N, N m) the pose loop had learned when the axis last
    /// started tracking: what the velocity integral starts from again at the release, without
    /// the drag it learned while cruising.
    carried: [f64; 6],
    disabled: [bool; MAX_MOTORS],
    was_enabled: bool,
    /// How each axis is controlled, from the sources that are fresh ([`crate::sources`]).
    feedback: [Feedback; 6],
    /// Axes whose measurement changed source this tick.
    recapture: [bool; 6],
}

impl ChassisController {
    /// A controller for `params` (which the caller has validated).
    pub fn new(params: &ChassisControllerParams) -> Result<Self, ControllerError> {
        let mut controller = Self {
            params: params.clone(),
            allocator: Allocator::from_params(params)?,
            throttle_map: throttle_map(params)?,
            velocity_limits: [PidLimits {
                integral_limit: 0.0,
                derivative_filter_s: 0.0,
            }; 6],
            keeping: keeping_settings(params),
            velocity_pids: [Pid::default(); 6],
            shapers: [Shaper::default(); 6],
            shaping: crate::shaping::axis_limits(params),
            keeper: StationKeeper::default(),
            saturation: [Saturation::None; 6],
            was_tracking: [false; 6],
            was_holding: [false; 6],
            carried: [0.0; 6],
            disabled: [false; MAX_MOTORS],
            was_enabled: false,
            feedback: [Feedback::Full; 6],
            recapture: [false; 6],
        };
        controller.velocity_limits = velocity_limits(params);
        controller.set_disabled_motors(&params.disabled_motors)?;
        Ok(controller)
    }

    /// Takes over `previous`'s state: PID integrals and filters, the hold target and each
    /// axis's mode, the saturation flags and whether it was enabled. A controller built from
    /// new parameters off the control thread can then replace the running one between ticks
    /// with no jump and no allocation.
    pub fn adopt_state(&mut self, previous: &ChassisController) {
        self.velocity_pids = previous.velocity_pids;
        self.shapers = previous.shapers;
        self.keeper = previous.keeper;
        self.saturation = previous.saturation;
        self.was_tracking = previous.was_tracking;
        self.was_holding = previous.was_holding;
        self.carried = previous.carried;
        self.was_enabled = previous.was_enabled;
        self.feedback = previous.feedback;
    }

    /// How each axis is controlled from the next tick on (all [`Feedback::Full`] unless set):
    /// the supervisor sets it every tick from the fresh sources. An axis without
    /// [`Feedback::Full`] holds no pose (its target follows the vehicle, and is taken where the
    /// vehicle is when the pose source returns); with [`Feedback::FeedForward`] its velocity
    /// loop is off too. [`Feedback::Off`] counts as feed-forward here: the supervisor gives
    /// zero thrust when every axis is off.
    pub fn set_feedback(&mut self, feedback: [Feedback; 6]) {
        self.feedback = feedback;
    }

    /// The marked axes' measurement changed source (odometry to pressure, IMU to odometry):
    /// at the next tick their hold target is taken where the vehicle is, since the new
    /// source's frame need not be the old one's; their integrals are kept.
    pub fn recapture(&mut self, axes: [bool; 6]) {
        self.recapture = axes;
    }

    /// How each axis is controlled.
    pub fn feedback(&self) -> &[Feedback; 6] {
        &self.feedback
    }

    /// The parameters in use.
    pub fn params(&self) -> &ChassisControllerParams {
        &self.params
    }

    /// Number of motors.
    pub fn motor_count(&self) -> usize {
        self.allocator.motor_count()
    }

    /// Holds the listed motors at 0 N from the next tick on; the others take over their share.
    pub fn set_disabled_motors(&mut self, motors: &[usize]) -> Result<(), ControllerError> {
        let count = self.motor_count();
        if let Some(&index) = motors.iter().find(|&&m| m >= count) {
            return Err(ControllerError::MotorIndex { index, count });
        }
        let mut lower = [0.0; MAX_MOTORS];
        let mut upper = [0.0; MAX_MOTORS];
        let mut disabled = [false; MAX_MOTORS];
        for i in 0..count {
            disabled[i] = motors.contains(&i);
            if !disabled[i] {
                lower[i] = self.params.motor_lower_bounds[i];
                upper[i] = self.params.motor_upper_bounds[i];
            }
        }
        self.allocator
            .set_bounds(&lower[..count], &upper[..count])?;
        self.disabled = disabled;
        self.params.disabled_motors = motors.to_vec();
        Ok(())
    }

    /// Which motors are held at 0 N now, in motor order: the configured `disabled_motors` and
    /// any set at run time ([`Self::set_motor_disabled`]).
    pub fn disabled(&self) -> &[bool] {
        &self.disabled[..self.motor_count()]
    }

    /// Holds `motor` at 0 N (or gives it its bounds back) from the next tick on, the others
    /// taking over its share. Unlike [`Self::set_disabled_motors`] this allocates nothing, so
    /// the control thread may call it (a detected thruster fault); `params().disabled_motors`
    /// stays the configured set. An index beyond the motors is ignored.
    pub fn set_motor_disabled(&mut self, motor: usize, disabled: bool) {
        let n = self.motor_count();
        if motor >= n {
            return;
        }
        let mut lower = [0.0; MAX_MOTORS];
        let mut upper = [0.0; MAX_MOTORS];
        lower[..n].copy_from_slice(self.allocator.lower_bounds());
        upper[..n].copy_from_slice(self.allocator.upper_bounds());
        (lower[motor], upper[motor]) = if disabled {
            (0.0, 0.0)
        } else {
            (
                self.params.motor_lower_bounds[motor],
                self.params.motor_upper_bounds[motor],
            )
        };
        // The bounds come from validated params or zero: set_bounds cannot refuse them.
        if self.allocator.set_bounds(&lower[..n], &upper[..n]).is_ok() {
            self.disabled[motor] = disabled;
        }
    }

    /// The station keeper's hold target.
    pub fn hold_target(&self) -> &Pose {
        self.keeper.target()
    }

    /// One control period. `dt_s` is the measured time since the previous tick (s).
    pub fn tick(&mut self, inputs: &Inputs, dt_s: f64) -> Outputs {
        let n = self.motor_count();
        let (pose, twist) = match check_inputs(inputs, dt_s) {
            Ok(checked) => checked,
            // The state is kept: one bad message must not move the hold target.
            Err(fault) => return Outputs::idle(n, *self.keeper.target(), Some(fault)),
        };
        if !inputs.enabled {
            self.was_enabled = false;
            return Outputs::idle(n, *self.keeper.target(), None);
        }
        if !self.was_enabled {
            self.reset_state(&pose);
            self.was_enabled = true;
        }
        if let Some(command) = &inputs.hold_command {
            self.keeper.apply(command, &pose);
        }

        let learned = self.keeper.integrals();
        self.keeper
            .set_pose_free(std::array::from_fn(|k| self.feedback[k] != Feedback::Full));
        self.keeper.recapture(self.recapture);
        self.recapture = [false; 6];
        let hold = self.keeper.update(
            &self.keeping,
            &inputs.command,
            &pose,
            &twist,
            dt_s,
            &self.saturation,
        );
        let (setpoint, velocity, acceleration) =
            self.velocity_term(&inputs.command, &twist, &learned, dt_s);
        let (drag, restoring) = self.model_terms(&setpoint, &pose.orientation);
        let wrench = velocity + acceleration + drag + restoring + hold.wrench;
        if wrench.iter().any(|v| !v.is_finite()) {
            self.reset_state(&pose);
            return Outputs::idle(n, *self.keeper.target(), Some(Fault::NonFiniteWrench));
        }
        let (allocation, throttle) = self.allocate(&wrench);
        Outputs {
            reference: setpoint,
            velocity,
            drag,
            restoring,
            acceleration,
            hold: hold.wrench,
            wrench,
            allocation,
            throttle,
            locked: hold.locked,
            hold_error: hold.error,
            hold_target: *self.keeper.target(),
            fault: None,
            active: true,
        }
    }

    /// The model's feed-forward (body frame, N and N m): the drag of the velocity setpoint
    /// through the drag effect matrix, and the compensation of the restoring wrench of
    /// gravity and buoyancy at `orientation` (its torque scaled by
    /// `restoring_torque_fraction`).
    fn model_terms(
        &self,
        setpoint: &Vector6<f64>,
        orientation: &UnitQuaternion<f64>,
    ) -> (Vector6<f64>, Vector6<f64>) {
        let p = &self.params;
        let drag = drag_feedforward(
            setpoint,
            p.water_density,
            &p.drag_coefficients,
            &p.drag_areas,
            &p.drag_effect_matrix,
        );
        let mut restoring = -restoring_wrench(
            orientation,
            p.robot_mass,
            p.robot_volume,
            p.water_density,
            p.gravity,
            &p.center_of_buoyancy,
        );
        restoring
            .fixed_rows_mut::<3>(3)
            .scale_mut(p.restoring_torque_fraction);
        (drag, restoring)
    }

    /// The velocity loop on the axes that track a command: the shaped reference
    /// ([`crate::shaping`]), the velocity PID on it and the acceleration feed-forward. The
    /// other axes get a zero setpoint, so a zero command still resists motion, and their
    /// integral holds still. `learned` is the pose loop's integral before this tick, handed to
    /// an axis that starts tracking. Returns the setpoint, the PID wrench and the feed-forward.
    fn velocity_term(
        &mut self,
        command: &Vector6<f64>,
        twist: &Vector6<f64>,
        learned: &[f64; 6],
        dt_s: f64,
    ) -> (Vector6<f64>, Vector6<f64>, Vector6<f64>) {
        let modes = *self.keeper.modes();
        let mut setpoint = Vector6::zeros();
        let mut velocity = Vector6::zeros();
        let mut acceleration = Vector6::zeros();
        for k in 0..6 {
            let tracking = modes[k] == AxisMode::Tracking;
            self.hand_over(k, modes[k], twist[k], learned[k]);
            let mut saturation = self.saturation[k];
            if tracking {
                setpoint[k] = self.shapers[k].update(&self.shaping[k], command[k], dt_s);
                let rate = self.shapers[k].rate();
                acceleration[k] = self.params.total_mass_inertia[k] * rate;
                if rate != 0.0 {
                    // While the reference still moves, the lag behind it is the plant's
                    // response time, not a disturbance: integrated, it is released as
                    // overshoot once the reference stops (docs/control-law.md).
                    saturation = Saturation::Both;
                }
            } else {
                self.shapers[k].reset_to(0.0);
                // Holding or settling, the velocity loop only damps: the pose loop's integral
                // takes the steady disturbances, and an integral of -v here would fight the
                // pose loop whenever it moves the vehicle (a new hold target).
                saturation = Saturation::Both;
            }
            if matches!(self.feedback[k], Feedback::FeedForward | Feedback::Off) {
                // No velocity measurement: the model's terms alone drive this axis.
                self.velocity_pids[k].reset();
                continue;
            }
            let gains = if k < 3 {
                &self.params.pid_gains_vel_linear
            } else {
                &self.params.pid_gains_vel_angular
            };
            velocity[k] = self.velocity_pids[k]
                .update(
                    gains,
                    &self.velocity_limits[k],
                    setpoint[k],
                    twist[k],
                    dt_s,
                    saturation,
                )
                .output();
        }
        (setpoint, velocity, acceleration)
    }

    /// The integrals' hand-overs on axis `k` as its mode changes. The steady disturbance (a
    /// current) stays applied through a whole release cycle: the pose integral becomes the
    /// velocity integral when the axis starts tracking, the velocity integral restarts from
    /// that value at the release (what it learned while cruising is mostly drag, which would
    /// push the vehicle on past where it stops), and it becomes the pose integral when the
    /// axis captures its target.
    fn hand_over(&mut self, k: usize, mode: AxisMode, speed: f64, learned: f64) {
        let tracking = mode == AxisMode::Tracking;
        let holding = mode == AxisMode::Holding;
        let limit = self.velocity_limits[k].integral_limit;
        let pid = &mut self.velocity_pids[k];
        if tracking && !self.was_tracking[k] {
            // The reference starts where the vehicle is, so shaping adds no jump. Settling,
            // the pose loop has learned nothing yet: the disturbance is still the carried one.
            self.shapers[k].reset_to(speed);
            if self.was_holding[k] {
                self.carried[k] = learned;
            }
            pid.set_integral(self.carried[k], limit);
        }
        if self.was_tracking[k] && !tracking {
            pid.reset();
            pid.set_integral(self.carried[k], limit);
        }
        if holding && !self.was_holding[k] {
            let pose_limit = self.keeping.limits[k].integral_limit;
            self.keeper.set_integral(k, pid.integral(), pose_limit);
            pid.reset();
        }
        self.was_tracking[k] = tracking;
        self.was_holding[k] = holding;
    }

    /// Thrusts for `wrench`, the anti-windup flags from what the bounds cut, and the throttles
    /// (zero for disabled motors).
    fn allocate(&mut self, wrench: &Vector6<f64>) -> (Allocation, [f64; MAX_MOTORS]) {
        let allocation = self.allocator.solve(wrench);
        let loss = self.allocator.saturation_loss(wrench, &allocation);
        self.saturation = axis_saturation(&loss, wrench);
        let mut throttle = [0.0; MAX_MOTORS];
        for (i, &thrust) in allocation.thrust().iter().enumerate() {
            if !self.disabled[i] {
                throttle[i] = self.throttle_map.throttle(i, thrust);
            }
        }
        (allocation, throttle)
    }

    fn reset_state(&mut self, pose: &Pose) {
        self.velocity_pids = [Pid::default(); 6];
        self.shapers = [Shaper::default(); 6];
        self.keeper.reset(pose);
        self.saturation = [Saturation::None; 6];
        self.was_tracking = [false; 6];
        self.was_holding = [false; 6];
        self.carried = [0.0; 6];
    }
}

/// Per axis, which way the thrust bounds cut the wrench: the sign of the allocator's
/// saturation loss where it is more than round-off (the regularisation's bias does not count:
/// integral action is what removes it).
fn axis_saturation(saturation_loss: &Vector6<f64>, wrench: &Vector6<f64>) -> [Saturation; 6] {
    std::array::from_fn(|k| {
        let loss = saturation_loss[k];
        let significant = 1e-9 * (1.0 + wrench[k].abs());
        if loss > significant {
            Saturation::Positive
        } else if loss < -significant {
            Saturation::Negative
        } else {
            Saturation::None
        }
    })
}

fn check_inputs(inputs: &Inputs, dt_s: f64) -> Result<(Pose, Vector6<f64>), Fault> {
    if !(dt_s > 0.0 && dt_s <= MAX_TICK_DT_S) {
        return Err(Fault::TimeStep(dt_s));
    }
    let odometry = &inputs.odometry;
    let finite = |values: &[f64], field| {
        if values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(Fault::NonFinite(field))
        }
    };
    finite(inputs.command.as_slice(), InputField::Command)?;
    finite(odometry.position.as_slice(), InputField::Position)?;
    finite(
        odometry.orientation.coords.as_slice(),
        InputField::Orientation,
    )?;
    finite(odometry.twist.as_slice(), InputField::Twist)?;
    if inputs.command.amax() > MAX_SPEED {
        return Err(Fault::OutOfRange(InputField::Command));
    }
    if odometry.twist.amax() > MAX_SPEED {
        return Err(Fault::OutOfRange(InputField::Twist));
    }
    if odometry.position.amax() > MAX_POSITION_M {
        return Err(Fault::OutOfRange(InputField::Position));
    }
    let orientation = unit_quaternion(&odometry.orientation)?;
    if let Some(command) = &inputs.hold_command {
        let target = &command.pose;
        let values = target
            .position
            .iter()
            .chain(target.orientation.coords.iter());
        if values.clone().any(|v| !v.is_finite()) {
            return Err(Fault::NonFinite(InputField::HoldCommand));
        }
        if target.position.amax() > MAX_POSITION_M {
            return Err(Fault::OutOfRange(InputField::HoldCommand));
        }
    }
    Ok((
        Pose {
            position: odometry.position,
            orientation,
        },
        odometry.twist,
    ))
}

/// Normalises a received quaternion whose norm is within tolerance of 1.
pub fn unit_quaternion(q: &Quaternion<f64>) -> Result<UnitQuaternion<f64>, Fault> {
    let norm = q.norm();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(Fault::QuaternionNorm(norm));
    }
    Ok(UnitQuaternion::new_normalize(*q))
}

fn throttle_map(params: &ChassisControllerParams) -> Result<ThrottleMap, ThrusterError> {
    ThrottleMap::new(
        params.thruster_model,
        params.supply_voltage,
        params.motor_lower_bounds.as_slice(),
        params.motor_upper_bounds.as_slice(),
    )
}

fn velocity_limits(params: &ChassisControllerParams) -> [PidLimits; 6] {
    std::array::from_fn(|k| PidLimits {
        integral_limit: params.velocity_integral_limit[k],
        derivative_filter_s: params.derivative_filter_s,
    })
}

fn keeping_settings(params: &ChassisControllerParams) -> StationKeepingSettings {
    StationKeepingSettings {
        linear_gains: params.pid_gains_pose_linear,
        angular_gains: params.pid_gains_pose_angular,
        limits: std::array::from_fn(|k| PidLimits {
            integral_limit: params.pose_integral_limit[k],
            derivative_filter_s: params.derivative_filter_s,
        }),
        deadband: params.pose_lock_deadband,
        capture_speed: params.hold_capture_speed,
        capture_timeout_s: params.hold_capture_timeout_s,
        error_limit: params.pose_error_limit,
    }
}
