//! Where each axis's feedback comes from: odometry, or the IMU, the pressure sensor and the
//! DVL on their own, decided every tick from what is fresh ([`SourceFusion::update`], run by
//! the [`crate::supervisor::Supervisor`], so the node and the simulator decide alike).
//!
//! The mode table (docs/sensors.md has it with the reasons):
//!
//! | fresh sources           | roll, pitch, yaw | z (depth)          | x, y (surge, sway)  |
//! |-------------------------|------------------|--------------------|---------------------|
//! | odometry                | full / odometry  | full / odometry    | full / odometry     |
//! | IMU + pressure + DVL    | full / IMU       | full / pressure    | velocity / DVL      |
//! | IMU + pressure          | full / IMU       | full / pressure    | feed-forward        |
//! | IMU + DVL               | full / IMU       | velocity / DVL     | velocity / DVL      |
//! | IMU                     | full / IMU       | feed-forward       | feed-forward        |
//! | no attitude source      | off              | off                | off                 |
//!
//! "Full" is the controller's whole law (pose hold and velocity loop), "velocity" the velocity
//! loop without a pose to hold, "feed-forward" the model's terms alone (drag at the commanded
//! velocity, restoring compensation, acceleration). With [`OdometryLoss::ZeroThrust`] every
//! row but the first is off, as before these sources existed.
//!
//! Frames: the IMU's orientation is world (ENU) <- body and its angular velocity body FLU
//! (REP-145, the IMU mounted along `base_link` or its driver rotating into it); depth is
//! metres below the surface from absolute pressure; the DVL's velocity is in its own frame,
//! rotated by its mounting and moved to the body origin with its lever arm here.
//!
//! So that switching sources moves nothing, the estimate is kept in odometry's frame: while
//! odometry and the IMU are both fresh, the heading offset between them is learned, and the
//! offset between odometry's z and minus the depth likewise (each low-passed,
//! [`ALIGNMENT_TIME_CONSTANT_S`]); without odometry the IMU's heading and minus the depth are
//! used shifted by the last offsets (zero when odometry never came). x and y keep the last
//! odometry position: no axis holds them without odometry.
//!
//! The vertical velocity without DVL comes from the depth alone: an alpha-beta observer (a
//! second-order observer with bandwidth [`DEPTH_OBSERVER_BANDWIDTH_RAD_S`] and damping
//! [`DEPTH_OBSERVER_DAMPING`], run at each new pressure sample). Its lag: a constant vertical
//! acceleration `a` leaves a velocity error of `2 zeta a / omega` (`a` times 0.117 s) and a
//! depth error of `a / omega^2`; a constant speed leaves none.

use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};

use crate::controller::{Odometry, QUATERNION_NORM_TOLERANCE};
use crate::supervisor::Stamped;

/// Bandwidth of the depth observer (rad/s).
pub const DEPTH_OBSERVER_BANDWIDTH_RAD_S: f64 = 12.0;
/// Damping ratio of the depth observer.
pub const DEPTH_OBSERVER_DAMPING: f64 = 0.7;
/// Time constant of the heading and depth alignment to odometry (s).
pub const ALIGNMENT_TIME_CONSTANT_S: f64 = 1.0;
/// Largest accepted depth (m): below it a reading is a fault, not a depth (full ocean depth
/// is about 11 km; a 30 bar sensor reads to about 290 m).
pub const MAX_DEPTH_M: f64 = 12_000.0;
/// Most a reading may lie above the surface (m) before it is refused: the surface pressure
/// varies with the weather (about 5 kPa, half a metre of water) and a sensor has an offset.
pub const MAX_HEIGHT_ABOVE_SURFACE_M: f64 = 2.0;

/// One IMU sample as `sensor_msgs/Imu` carries it (REP-145).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Orientation world (ENU) <- body, as received (normalised here).
    pub orientation: Quaternion<f64>,
    /// Angular velocity, body FLU (rad/s).
    pub angular_velocity: Vector3<f64>,
}

impl Default for ImuSample {
    fn default() -> Self {
        Self {
            orientation: Quaternion::identity(),
            angular_velocity: Vector3::zeros(),
        }
    }
}

/// The latest samples of the sensors besides odometry, each with the time it arrived.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorInputs {
    /// The latest IMU sample.
    pub imu: Stamped<ImuSample>,
    /// The latest absolute pressure (Pa), as `sensor_msgs/FluidPressure` carries it.
    pub pressure_pa: Stamped<f64>,
    /// The latest DVL velocity in the DVL's own frame (m/s).
    pub dvl_velocity: Stamped<Vector3<f64>>,
}

/// What the supervisor does when odometry is stale.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OdometryLoss {
    /// Keep attitude, heading and depth from the IMU and the pressure sensor (the mode table).
    #[default]
    Degrade,
    /// Zero thrust, as before these sources: the vehicle surfaces if it is buoyant.
    ZeroThrust,
}

/// The sensors' freshness timeouts and conversions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorSettings {
    /// An IMU sample older than this (ns) is stale.
    pub imu_timeout_ns: u64,
    /// A pressure sample older than this (ns) is stale.
    pub pressure_timeout_ns: u64,
    /// A DVL sample older than this (ns) is stale.
    pub dvl_timeout_ns: u64,
    /// What stale odometry does.
    pub odometry_loss: OdometryLoss,
    /// Absolute pressure at the surface (Pa).
    pub surface_pressure_pa: f64,
    /// The DVL's mounting: body <- DVL.
    pub dvl_mounting: UnitQuaternion<f64>,
    /// The DVL's position from the body origin, body FLU (m).
    pub dvl_lever_arm_m: Vector3<f64>,
}

impl Default for SensorSettings {
    /// The node's defaults: IMU 0.1 s, pressure 0.25 s, DVL 0.5 s, degrade, 101325 Pa, DVL
    /// along the body at the origin.
    fn default() -> Self {
        Self {
            imu_timeout_ns: 100_000_000,
            pressure_timeout_ns: 250_000_000,
            dvl_timeout_ns: 500_000_000,
            odometry_loss: OdometryLoss::Degrade,
            surface_pressure_pa: 101_325.0,
            dvl_mounting: UnitQuaternion::identity(),
            dvl_lever_arm_m: Vector3::zeros(),
        }
    }
}

/// How an axis is controlled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Feedback {
    /// Pose hold and velocity loop (the whole law).
    Full,
    /// The velocity loop without a pose to hold.
    Velocity,
    /// The model's feed-forward alone.
    FeedForward,
    /// No thrust (no attitude source).
    #[default]
    Off,
}

impl Feedback {
    /// Its name in diagnostics.
    pub fn name(self) -> &'static str {
        match self {
            Self::Full => "full",
            Self::Velocity => "velocity",
            Self::FeedForward => "feed-forward",
            Self::Off => "off",
        }
    }
}

/// Which sensor an axis's feedback comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Source {
    /// The odometry stream.
    Odometry,
    /// The IMU.
    Imu,
    /// The pressure sensor.
    Pressure,
    /// The DVL.
    Dvl,
    /// None (feed-forward or off).
    #[default]
    None,
}

impl Source {
    /// Its name in diagnostics.
    pub fn name(self) -> &'static str {
        match self {
            Self::Odometry => "odometry",
            Self::Imu => "imu",
            Self::Pressure => "pressure",
            Self::Dvl => "dvl",
            Self::None => "none",
        }
    }
}

/// One axis's mode: how it is controlled and from which source.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AxisSource {
    /// How.
    pub feedback: Feedback,
    /// From what.
    pub source: Source,
}

impl AxisSource {
    const fn new(feedback: Feedback, source: Source) -> Self {
        Self { feedback, source }
    }
}

/// Which sources were fresh this tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Freshness {
    /// Odometry.
    pub odometry: bool,
    /// IMU (and valid).
    pub imu: bool,
    /// Pressure (and a valid depth).
    pub pressure: bool,
    /// DVL (and finite).
    pub dvl: bool,
}

/// The mode of each axis `[x, y, z, roll, pitch, yaw]` for what is fresh: the mode table.
pub fn axis_modes(fresh: Freshness, loss: OdometryLoss) -> [AxisSource; 6] {
    use Feedback::{FeedForward, Full, Off, Velocity};
    if fresh.odometry {
        return [AxisSource::new(Full, Source::Odometry); 6];
    }
    if loss == OdometryLoss::ZeroThrust || !fresh.imu {
        return [AxisSource::new(Off, Source::None); 6];
    }
    let attitude = AxisSource::new(Full, Source::Imu);
    let horizontal = if fresh.dvl {
        AxisSource::new(Velocity, Source::Dvl)
    } else {
        AxisSource::new(FeedForward, Source::None)
    };
    let vertical = if fresh.pressure {
        AxisSource::new(Full, Source::Pressure)
    } else {
        horizontal
    };
    [
        horizontal, horizontal, vertical, attitude, attitude, attitude,
    ]
}

/// Depth below the surface (m, positive down) from absolute pressure (Pa): `(p - p0) / (rho g)`.
/// `None` for a non-finite pressure or a depth outside `[-MAX_HEIGHT_ABOVE_SURFACE_M,
/// MAX_DEPTH_M]`.
pub fn depth_from_pressure(
    pressure_pa: f64,
    surface_pressure_pa: f64,
    water_density: f64,
    gravity: f64,
) -> Option<f64> {
    let depth = (pressure_pa - surface_pressure_pa) / (water_density * gravity);
    (depth.is_finite() && (-MAX_HEIGHT_ABOVE_SURFACE_M..=MAX_DEPTH_M).contains(&depth))
        .then_some(depth)
}

/// The body origin's velocity (body FLU, m/s) from a DVL's velocity in its own frame: rotated
/// into the body by its `mounting` (body <- DVL), minus the part the rotation `omega` (rad/s,
/// body) gives its `lever_arm` (m, body): `v = R v_dvl - omega x r`.
pub fn dvl_body_velocity(
    velocity_dvl: &Vector3<f64>,
    mounting: &UnitQuaternion<f64>,
    lever_arm: &Vector3<f64>,
    omega: &Vector3<f64>,
) -> Vector3<f64> {
    mounting * velocity_dvl - omega.cross(lever_arm)
}

/// The IMU's orientation normalised, `None` if not finite or its norm is off by more than
/// [`QUATERNION_NORM_TOLERANCE`]; the angular velocity must be finite.
pub fn valid_imu(sample: &ImuSample) -> Option<UnitQuaternion<f64>> {
    let q = &sample.orientation;
    let finite = q.coords.iter().chain(sample.angular_velocity.iter());
    if !finite.into_iter().all(|v| v.is_finite()) {
        return None;
    }
    let norm = q.norm();
    ((norm - 1.0).abs() <= QUATERNION_NORM_TOLERANCE).then(|| UnitQuaternion::new_normalize(*q))
}

/// The depth observer's state: depth and its rate, at the last sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct DepthObserver {
    depth_m: f64,
    rate_m_s: f64,
    sample_ns: u64,
    started: bool,
}

impl DepthObserver {
    /// Takes in a depth sample that arrived at `at_ns` (alpha-beta step from the last one).
    fn correct(&mut self, depth_m: f64, at_ns: u64, restart: bool) {
        if !self.started || restart {
            *self = Self {
                depth_m,
                rate_m_s: 0.0,
                sample_ns: at_ns,
                started: true,
            };
            return;
        }
        let dt = at_ns.saturating_sub(self.sample_ns) as f64 * 1e-9;
        if dt <= 0.0 {
            return;
        }
        let w = DEPTH_OBSERVER_BANDWIDTH_RAD_S;
        let alpha = (2.0 * DEPTH_OBSERVER_DAMPING * w * dt).min(1.0);
        let beta = (w * w * dt * dt).min(2.0 * (2.0 - alpha) - 1e-3);
        let predicted = self.depth_m + self.rate_m_s * dt;
        let innovation = depth_m - predicted;
        self.depth_m = predicted + alpha * innovation;
        self.rate_m_s += beta / dt * innovation;
        self.sample_ns = at_ns;
    }

    /// The depth extrapolated to `now_ns` (m) and its rate (m/s).
    fn at(&self, now_ns: u64) -> (f64, f64) {
        let dt = now_ns.saturating_sub(self.sample_ns) as f64 * 1e-9;
        (self.depth_m + self.rate_m_s * dt, self.rate_m_s)
    }
}

/// The offsets that keep the IMU's heading and the depth in odometry's frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Alignment {
    /// Odometry's heading minus the IMU's (rad, about world z).
    yaw_rad: Option<f64>,
    /// Odometry's z minus (minus the depth) (m).
    z_m: Option<f64>,
}

fn low_pass(state: &mut Option<f64>, measured: f64, gain: f64, wrap: bool) {
    *state = Some(match *state {
        None => measured,
        Some(previous) => {
            let mut step = measured - previous;
            if wrap {
                step = wrap_angle(step);
            }
            let next = previous + gain * step;
            if wrap { wrap_angle(next) } else { next }
        }
    });
}

fn wrap_angle(angle: f64) -> f64 {
    let wrapped = (angle + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU);
    wrapped - std::f64::consts::PI
}

/// Heading (rad about world z) of an orientation world <- body.
fn heading(q: &UnitQuaternion<f64>) -> f64 {
    q.euler_angles().2
}

/// The physical constants a depth needs, from the controller's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Water {
    /// Water density (kg/m^3).
    pub density: f64,
    /// Gravity (m/s^2).
    pub gravity: f64,
}

/// What one update gives the controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fused {
    /// The state estimate, in odometry's form and frame.
    pub odometry: Odometry,
    /// Each axis's mode.
    pub axes: [AxisSource; 6],
    /// What was fresh.
    pub fresh: Freshness,
    /// Axes whose source changed to one whose frame is not aligned with the old one's (the
    /// first odometry after the IMU drove alone): their hold target is to be taken where the
    /// vehicle is. x and y are not marked: the controller takes them afresh whenever their
    /// position returns.
    pub recapture: [bool; 6],
}

impl Fused {
    /// Whether any axis is driven (an attitude source is fresh).
    pub fn drives(&self) -> bool {
        self.axes.iter().any(|a| a.feedback != Feedback::Off)
    }

    /// The feedback per axis.
    pub fn feedback(&self) -> [Feedback; 6] {
        std::array::from_fn(|k| self.axes[k].feedback)
    }
}

/// The estimate of the state from whatever is fresh, and each axis's mode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SourceFusion {
    depth: DepthObserver,
    alignment: Alignment,
    last_odometry: Odometry,
    last_step_ns: u64,
    pressure_was_fresh: bool,
    last_axes: Option<[AxisSource; 6]>,
}

impl SourceFusion {
    /// One tick at `now_ns`: freshness, the depth observer, the alignment, the estimate and
    /// the modes. `odometry_fresh` is the supervisor's odometry watchdog. Allocates nothing.
    pub fn update(
        &mut self,
        now_ns: u64,
        odometry: &Stamped<Odometry>,
        odometry_fresh: bool,
        sensors: &SensorInputs,
        settings: &SensorSettings,
        water: Water,
    ) -> Fused {
        let dt_s = now_ns.saturating_sub(self.last_step_ns) as f64 * 1e-9;
        self.last_step_ns = now_ns;
        let fresh_at = |received_ns: u64, timeout_ns: u64| {
            received_ns != 0 && now_ns.saturating_sub(received_ns) <= timeout_ns
        };
        let imu = valid_imu(&sensors.imu.value)
            .filter(|_| fresh_at(sensors.imu.received_ns, settings.imu_timeout_ns));
        let pressure_fresh = self.observe_depth(now_ns, sensors, settings, water);
        let dvl = sensors
            .dvl_velocity
            .value
            .iter()
            .all(|v| v.is_finite())
            .then_some(sensors.dvl_velocity.value)
            .filter(|_| fresh_at(sensors.dvl_velocity.received_ns, settings.dvl_timeout_ns));
        let fresh = Freshness {
            odometry: odometry_fresh,
            imu: imu.is_some(),
            pressure: pressure_fresh,
            dvl: dvl.is_some(),
        };
        let axes = axis_modes(fresh, settings.odometry_loss);
        let recapture = self.recapture(&axes);
        self.last_axes = Some(axes);
        if odometry_fresh {
            self.last_odometry = odometry.value;
            self.align(&odometry.value, imu.as_ref(), pressure_fresh, now_ns, dt_s);
            return Fused {
                odometry: odometry.value,
                axes,
                fresh,
                recapture,
            };
        }
        let estimate = match imu {
            Some(orientation) => self.estimate(now_ns, &orientation, sensors, dvl, settings, fresh),
            None => self.last_odometry,
        };
        Fused {
            odometry: estimate,
            axes,
            fresh,
            recapture,
        }
    }

    /// The axes whose pose source changed without an alignment between the two frames.
    fn recapture(&self, axes: &[AxisSource; 6]) -> [bool; 6] {
        let Some(last) = self.last_axes else {
            return [false; 6];
        };
        let heading = self.alignment.yaw_rad.is_some();
        // Roll and pitch are the gravity's in every source; the heading and the depth need
        // their offsets. x and y: see `Fused::recapture`.
        let aligned = [
            true,
            true,
            self.alignment.z_m.is_some(),
            heading,
            heading,
            heading,
        ];
        let pose = |a: &AxisSource| a.feedback == Feedback::Full;
        std::array::from_fn(|k| {
            pose(&axes[k]) && pose(&last[k]) && last[k].source != axes[k].source && !aligned[k]
        })
    }

    /// Runs the depth observer on a new valid sample; whether the pressure is fresh and valid.
    fn observe_depth(
        &mut self,
        now_ns: u64,
        sensors: &SensorInputs,
        settings: &SensorSettings,
        water: Water,
    ) -> bool {
        let sample = sensors.pressure_pa;
        let depth = depth_from_pressure(
            sample.value,
            settings.surface_pressure_pa,
            water.density,
            water.gravity,
        );
        let fresh = sample.received_ns != 0
            && now_ns.saturating_sub(sample.received_ns) <= settings.pressure_timeout_ns
            && depth.is_some();
        if let (true, Some(depth)) = (fresh, depth)
            && sample.received_ns != self.depth.sample_ns
        {
            // After a gap the old rate means nothing: start again from the sample.
            self.depth
                .correct(depth, sample.received_ns, !self.pressure_was_fresh);
        }
        self.pressure_was_fresh = fresh;
        fresh
    }

    /// Learns the heading and depth offsets to odometry (low-passed).
    fn align(
        &mut self,
        odometry: &Odometry,
        imu: Option<&UnitQuaternion<f64>>,
        pressure_fresh: bool,
        now_ns: u64,
        dt_s: f64,
    ) {
        let gain = (dt_s / ALIGNMENT_TIME_CONSTANT_S).clamp(0.0, 1.0);
        let Some(odometry_q) = crate::controller::unit_quaternion(&odometry.orientation).ok()
        else {
            return;
        };
        if let Some(imu) = imu {
            let offset = heading(&odometry_q) - heading(imu);
            low_pass(&mut self.alignment.yaw_rad, wrap_angle(offset), gain, true);
        }
        if pressure_fresh && odometry.position.z.is_finite() {
            let (depth, _) = self.depth.at(now_ns);
            low_pass(
                &mut self.alignment.z_m,
                odometry.position.z + depth,
                gain,
                false,
            );
        }
    }

    /// The estimate without odometry: attitude from the IMU, z from the depth, velocities from
    /// the DVL or the depth's rate; x and y the last odometry's.
    fn estimate(
        &self,
        now_ns: u64,
        imu: &UnitQuaternion<f64>,
        sensors: &SensorInputs,
        dvl: Option<Vector3<f64>>,
        settings: &SensorSettings,
        fresh: Freshness,
    ) -> Odometry {
        let yaw = UnitQuaternion::from_axis_angle(
            &Vector3::z_axis(),
            self.alignment.yaw_rad.unwrap_or(0.0),
        );
        let orientation = yaw * imu;
        let omega = sensors.imu.value.angular_velocity;
        let mut position = self.last_odometry.position;
        let mut linear = Vector3::zeros();
        if fresh.pressure {
            let (depth, rate) = self.depth.at(now_ns);
            position.z = -depth + self.alignment.z_m.unwrap_or(0.0);
            // Only the vertical part is known: its body z component is the heave estimate.
            linear.z = (orientation.inverse() * Vector3::new(0.0, 0.0, -rate)).z;
        }
        if let Some(velocity) = dvl {
            let body = dvl_body_velocity(
                &velocity,
                &settings.dvl_mounting,
                &settings.dvl_lever_arm_m,
                &omega,
            );
            // A DVL measures heave directly, without the depth observer's lag.
            linear = body;
        }
        Odometry {
            position,
            orientation: *orientation.quaternion(),
            twist: Vector6::new(linear.x, linear.y, linear.z, omega.x, omega.y, omega.z),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Feedback::{FeedForward, Full, Off, Velocity};

    fn fresh(odometry: bool, imu: bool, pressure: bool, dvl: bool) -> Freshness {
        Freshness {
            odometry,
            imu,
            pressure,
            dvl,
        }
    }

    fn feedback(axes: [AxisSource; 6]) -> [Feedback; 6] {
        axes.map(|a| a.feedback)
    }

    #[test]
    fn the_mode_table_row_by_row() {
        let degrade = OdometryLoss::Degrade;
        let all = axis_modes(fresh(true, true, true, true), degrade);
        assert_eq!(all, [AxisSource::new(Full, Source::Odometry); 6]);
        let imu_depth = axis_modes(fresh(false, true, true, false), degrade);
        assert_eq!(
            feedback(imu_depth),
            [FeedForward, FeedForward, Full, Full, Full, Full]
        );
        assert_eq!(imu_depth[2].source, Source::Pressure);
        assert_eq!(imu_depth[5].source, Source::Imu);
        let with_dvl = axis_modes(fresh(false, true, true, true), degrade);
        assert_eq!(
            feedback(with_dvl),
            [Velocity, Velocity, Full, Full, Full, Full]
        );
        assert_eq!(with_dvl[0].source, Source::Dvl);
        let imu_dvl = axis_modes(fresh(false, true, false, true), degrade);
        assert_eq!(imu_dvl[2], AxisSource::new(Velocity, Source::Dvl));
        let imu_only = axis_modes(fresh(false, true, false, false), degrade);
        assert_eq!(
            feedback(imu_only),
            [FeedForward, FeedForward, FeedForward, Full, Full, Full]
        );
        // No attitude source, or the team's choice: zero thrust.
        let no_imu = axis_modes(fresh(false, false, true, true), degrade);
        assert_eq!(feedback(no_imu), [Off; 6]);
        let zero = axis_modes(fresh(false, true, true, true), OdometryLoss::ZeroThrust);
        assert_eq!(feedback(zero), [Off; 6]);
    }

    #[test]
    fn depth_is_gauge_pressure_over_rho_g() {
        // 1 m of fresh water: 1000 kg/m^3 x 9.81 m/s^2 x 1 m = 9810 Pa above the surface's.
        let depth = depth_from_pressure(101_325.0 + 9810.0, 101_325.0, 1000.0, 9.81);
        assert!((depth.expect("in range") - 1.0).abs() < 1e-12);
        assert_eq!(depth_from_pressure(f64::NAN, 101_325.0, 1000.0, 9.81), None);
        // 3 m above the surface (vacuum-ish readings, a wrong unit) and beyond full depth.
        assert_eq!(depth_from_pressure(71_895.0, 101_325.0, 1000.0, 9.81), None);
        assert_eq!(depth_from_pressure(2.0e8, 101_325.0, 1000.0, 9.81), None);
    }

    #[test]
    fn dvl_velocity_is_rotated_and_moved_to_the_origin() {
        // Mounted turned 90 deg left: its x is the body's y.
        let mounting = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let lever = Vector3::new(0.5, 0.0, 0.0);
        // Yawing at 1 rad/s, a sensor 0.5 m ahead moves 0.5 m/s to the left by itself.
        let omega = Vector3::new(0.0, 0.0, 1.0);
        let v = dvl_body_velocity(&Vector3::new(1.0, 0.0, 0.0), &mounting, &lever, &omega);
        assert!((v - Vector3::new(0.0, 0.5, 0.0)).norm() < 1e-12, "{v}");
    }

    #[test]
    fn imu_samples_are_checked() {
        let good = ImuSample::default();
        assert!(valid_imu(&good).is_some());
        let long = ImuSample {
            orientation: Quaternion::new(1.2, 0.0, 0.0, 0.0),
            ..good
        };
        assert!(valid_imu(&long).is_none());
        let nan = ImuSample {
            angular_velocity: Vector3::new(0.0, f64::NAN, 0.0),
            ..good
        };
        assert!(valid_imu(&nan).is_none());
    }

    #[test]
    fn the_depth_observer_follows_a_ramp_without_lag() {
        // A type-2 observer: a constant descent rate is followed with no steady error.
        let mut observer = DepthObserver::default();
        let period_ns = 20_000_000;
        for k in 1..=250u64 {
            let t = k * period_ns;
            observer.correct(0.1 * t as f64 * 1e-9, t, false);
        }
        let (depth, rate) = observer.at(250 * period_ns);
        assert!((rate - 0.1).abs() < 1e-4, "rate {rate}");
        assert!((depth - 0.5).abs() < 1e-4, "depth {depth}");
    }

    #[test]
    fn the_depth_observer_lags_a_constant_acceleration_by_two_zeta_over_omega() {
        let mut observer = DepthObserver::default();
        let period_ns = 1_000_000;
        let a = 0.2;
        let mut rate_error = 0.0;
        for k in 1..=10_000u64 {
            let t = k as f64 * 1e-3;
            observer.correct(0.5 * a * t * t, k * period_ns, false);
            rate_error = a * t - observer.rate_m_s;
        }
        let expected = 2.0 * DEPTH_OBSERVER_DAMPING * a / DEPTH_OBSERVER_BANDWIDTH_RAD_S;
        assert!(
            (rate_error - expected).abs() < 0.02 * expected,
            "{rate_error} vs {expected}"
        );
    }

    #[test]
    fn angles_wrap_into_plus_minus_pi() {
        assert!(
            (wrap_angle(3.0 * std::f64::consts::PI / 2.0) + std::f64::consts::FRAC_PI_2).abs()
                < 1e-12
        );
        let mut state = Some(3.1);
        low_pass(&mut state, -3.1, 0.5, true);
        let value = state.expect("set");
        assert!(value.abs() > 3.1, "through pi, not through 0: {value}");
    }
}
