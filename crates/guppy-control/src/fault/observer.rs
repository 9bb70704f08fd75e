//! The residual wrench: what the odometry's motion says acted on the vehicle beyond what the
//! model explains (thrust, gravity and buoyancy, drag, the rigid body's Coriolis terms). A
//! momentum observer (De Luca and Mattone, ICRA 2003): with `p = M v` the body momentum,
//! `r = K (p - p(0) - integral(tau_model + r))` is a first-order filtered estimate, of
//! bandwidth K, of the unmodelled wrench. It needs no differentiated velocity, so odometry
//! noise enters as `K M` times the velocity noise and is not amplified by a derivative.
//!
//! Body frame FLU, wrenches `[Fx, Fy, Fz, Tx, Ty, Tz]` in N and N m.

use nalgebra::{Matrix6, UnitQuaternion, Vector3, Vector6};

use crate::MAX_MOTORS;
use crate::feedforward::restoring_wrench;
use crate::params::ChassisControllerParams;

/// The vehicle model the residual is taken through. Body frame FLU, about the centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleModel {
    /// Rigid body plus added mass per axis (kg, kg m^2), taken as diagonal.
    pub mass_inertia: Vector6<f64>,
    /// Linear damping per axis (N s/m, N m s/rad).
    pub linear_damping: Vector6<f64>,
    /// Quadratic damping per axis (N s^2/m^2, N m s^2/rad^2): drag `q v |v|` on axis i.
    pub quadratic_damping: Vector6<f64>,
    /// Where each axis's quadratic drag acts (column = causing axis), as the params file's
    /// `drag_effect_matrix`.
    pub drag_effect: Matrix6<f64>,
    /// Dry mass (kg).
    pub mass_kg: f64,
    /// Displaced volume (m^3).
    pub volume_m3: f64,
    /// Water density (kg/m^3).
    pub water_density: f64,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// Centre of buoyancy from the centre of mass (m, body FLU).
    pub center_of_buoyancy: Vector3<f64>,
    /// Time constant of each thruster's first-order spin-up (s), >= 0: the thrust the model
    /// applies follows the commanded one through this lag.
    pub thrust_lag_s: f64,
}

/// The T200's spin-up time constant the default model assumes (s): about the propeller's
/// 0.1 s to reach a new speed on a step of the PWM (the simulator's thruster default).
pub const DEFAULT_THRUST_LAG_S: f64 = 0.1;

impl VehicleModel {
    /// The model the controller already has: `total_mass_inertia`, the drag feed-forward's
    /// `1/2 rho Cd A` through `drag_effect_matrix` (no linear damping), mass, volume, density,
    /// gravity and centre of buoyancy, and [`DEFAULT_THRUST_LAG_S`].
    pub fn from_params(params: &ChassisControllerParams) -> Self {
        let p = params;
        Self {
            mass_inertia: p.total_mass_inertia,
            linear_damping: Vector6::zeros(),
            quadratic_damping: Vector6::from_fn(|i, _| {
                0.5 * p.water_density * p.drag_coefficients[i] * p.drag_areas[i]
            }),
            drag_effect: p.drag_effect_matrix,
            mass_kg: p.robot_mass,
            volume_m3: p.robot_volume,
            water_density: p.water_density,
            gravity: p.gravity,
            center_of_buoyancy: p.center_of_buoyancy,
            thrust_lag_s: DEFAULT_THRUST_LAG_S,
        }
    }

    /// The damping wrench at body velocity `v` (opposing the motion: negative along it).
    pub fn damping(&self, v: &Vector6<f64>) -> Vector6<f64> {
        let quadratic = Vector6::from_fn(|i, _| self.quadratic_damping[i] * v[i] * v[i].abs());
        -(self.drag_effect * quadratic + self.linear_damping.component_mul(v))
    }

    /// The rigid-body and added-mass Coriolis wrench `-C(v) v` for a diagonal mass matrix.
    pub fn coriolis(&self, v: &Vector6<f64>) -> Vector6<f64> {
        let m = &self.mass_inertia;
        let linear = Vector3::new(v[0] * m[0], v[1] * m[1], v[2] * m[2]);
        let angular = Vector3::new(v[3] * m[3], v[4] * m[4], v[5] * m[5]);
        let w = Vector3::new(v[3], v[4], v[5]);
        let u = Vector3::new(v[0], v[1], v[2]);
        let force = -w.cross(&linear);
        let torque = -(w.cross(&angular) + u.cross(&linear));
        Vector6::new(force.x, force.y, force.z, torque.x, torque.y, torque.z)
    }

    /// Gravity and buoyancy at `orientation` (world <- body).
    pub fn restoring(&self, orientation: &UnitQuaternion<f64>) -> Vector6<f64> {
        restoring_wrench(
            orientation,
            self.mass_kg,
            self.volume_m3,
            self.water_density,
            self.gravity,
            &self.center_of_buoyancy,
        )
    }

    /// Every figure finite, masses and inertias positive, damping and lag not negative.
    pub fn is_valid(&self) -> bool {
        let finite = self.mass_inertia.iter().all(|v| v.is_finite() && *v > 0.0)
            && self
                .linear_damping
                .iter()
                .all(|v| v.is_finite() && *v >= 0.0)
            && self
                .quadratic_damping
                .iter()
                .all(|v| v.is_finite() && *v >= 0.0)
            && self.drag_effect.iter().all(|v| v.is_finite())
            && self.center_of_buoyancy.iter().all(|v| v.is_finite());
        let scalars = [
            self.mass_kg,
            self.volume_m3,
            self.water_density,
            self.gravity,
        ];
        finite
            && scalars.iter().all(|v| v.is_finite() && *v >= 0.0)
            && self.thrust_lag_s.is_finite()
            && self.thrust_lag_s >= 0.0
    }
}

/// The momentum observer's state. Fixed size: no heap.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Observer {
    /// Observer gain K (1/s): the residual's bandwidth.
    gain: f64,
    started: bool,
    momentum_start: Vector6<f64>,
    integral: Vector6<f64>,
    residual: Vector6<f64>,
    /// Thrust per motor through the spin-up lag (N).
    lagged_thrust: [f64; MAX_MOTORS],
}

impl Observer {
    pub(crate) fn new(gain: f64) -> Self {
        Self {
            gain,
            started: false,
            momentum_start: Vector6::zeros(),
            integral: Vector6::zeros(),
            residual: Vector6::zeros(),
            lagged_thrust: [0.0; MAX_MOTORS],
        }
    }

    /// Forgets everything: the next sample starts the observer afresh.
    pub(crate) fn reset(&mut self) {
        *self = Self::new(self.gain);
    }

    pub(crate) fn started(&self) -> bool {
        self.started
    }

    /// The residual wrench (N, N m, body FLU).
    pub(crate) fn residual(&self) -> &Vector6<f64> {
        &self.residual
    }

    /// Thrust per motor through the lag (N).
    pub(crate) fn lagged_thrust(&self) -> &[f64; MAX_MOTORS] {
        &self.lagged_thrust
    }

    /// Integrates the model's wrench over `dt_s` with `thrust` (N per motor, held over the
    /// interval) acting through `columns`, at the latest measured `twist` and `orientation`.
    pub(crate) fn advance(
        &mut self,
        model: &VehicleModel,
        columns: &[[f64; 6]],
        thrust: &[f64],
        twist: &Vector6<f64>,
        orientation: &UnitQuaternion<f64>,
        dt_s: f64,
    ) {
        if !self.started {
            return;
        }
        // The lag's exact step for a target held over the interval.
        let keep = if model.thrust_lag_s > 0.0 {
            (-dt_s / model.thrust_lag_s).exp()
        } else {
            0.0
        };
        let mut thrust_wrench = Vector6::zeros();
        for (i, column) in columns.iter().enumerate() {
            let lagged = &mut self.lagged_thrust[i];
            *lagged = thrust[i] + (*lagged - thrust[i]) * keep;
            for (k, a) in column.iter().enumerate() {
                thrust_wrench[k] += a * *lagged;
            }
        }
        let forcing = thrust_wrench
            + model.restoring(orientation)
            + model.damping(twist)
            + model.coriolis(twist);
        self.integral += (forcing + self.residual) * dt_s;
    }

    /// Takes in a new velocity sample `twist` (body, m/s and rad/s).
    pub(crate) fn measure(&mut self, model: &VehicleModel, twist: &Vector6<f64>) {
        let momentum = model.mass_inertia.component_mul(twist);
        if !self.started {
            self.started = true;
            self.momentum_start = momentum;
            self.integral = Vector6::zeros();
            self.residual = Vector6::zeros();
            return;
        }
        self.residual = (momentum - self.momentum_start - self.integral) * self.gain;
    }
}
