//! The 6-DOF rigid-body dynamics (Fossen 2021, ch. 6 and 10) and its fixed-step RK4 integrator.
//!
//! Equations, body FLU / world ENU, nu = `[u, v, w, p, q, r]`, nu_r = nu - nu_c:
//! ```text
//! p_dot = R(q) v                         (world position of the body origin)
//! q_dot = 1/2 q (x) (0, omega)           (attitude quaternion, world <- body)
//! M nu_dot = tau + g_r(q) - C_RB(nu) nu - C_A(nu_r) nu_r - D_lin nu_r - D_quad |nu_r| nu_r
//!            + M_A nu_c_dot
//! ```
//! with M = M_RB + M_A, the Coriolis-centripetal matrices from Fossen's Theorem 3.2 parametrised
//! by the momentum [p1; p2] = M nu:
//! C(nu) nu = [omega x p1; v x p1 + omega x p2] (skew-symmetric, so it does no work), the
//! restoring wrench g_r = [f_g + f_b; r_g x f_g + r_b x f_b] with f_g = R^T (0, 0, -W) and
//! f_b = R^T (0, 0, B), and the water current nu_c = [R^T v_c; 0] for a current v_c that is
//! irrotational and constant in world axes during a step, so nu_c_dot = [-omega x R^T v_c; 0].
//!
//! [`Dynamics`] holds only precomputed constants; the state is a [`RigidBodyState`] passed in,
//! so a step has no hidden inputs.

use nalgebra::{Matrix6, Quaternion, UnitQuaternion, Vector3, Vector6};

use crate::SimError;
use crate::model::VehicleModel;

/// The true kinematic state of the vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBodyState {
    /// Position of the body origin in the world frame (ENU, m).
    pub position_world_m: Vector3<f64>,
    /// Attitude: rotation world <- body (body FLU to world ENU), unit quaternion. Its ROS order
    /// is [`Self::orientation_xyzw`].
    pub orientation: UnitQuaternion<f64>,
    /// Body twist nu = `[u, v, w, p, q, r]`: linear velocity of the body origin (m/s) and angular
    /// velocity (rad/s), both in body FLU axes, relative to the world (not the water).
    pub twist_body: Vector6<f64>,
}

impl Default for RigidBodyState {
    /// At rest at the world origin, upright (body axes = world axes).
    fn default() -> Self {
        Self {
            position_world_m: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            twist_body: Vector6::zeros(),
        }
    }
}

impl RigidBodyState {
    /// The orientation as ROS orders a quaternion: `[x, y, z, w]`.
    pub fn orientation_xyzw(&self) -> [f64; 4] {
        let q = self.orientation.quaternion();
        [q.i, q.j, q.k, q.w]
    }

    /// Linear velocity `[u, v, w]` of the body origin, body FLU (m/s).
    pub fn linear_velocity_body_m_s(&self) -> Vector3<f64> {
        self.twist_body.fixed_rows::<3>(0).into_owned()
    }

    /// Angular velocity `[p, q, r]`, body FLU (rad/s).
    pub fn angular_velocity_body_rad_s(&self) -> Vector3<f64> {
        self.twist_body.fixed_rows::<3>(3).into_owned()
    }

    /// Linear velocity of the body origin in world ENU axes (m/s).
    pub fn linear_velocity_world_m_s(&self) -> Vector3<f64> {
        self.orientation * self.linear_velocity_body_m_s()
    }

    /// The first non-finite part of the state, if any.
    pub fn non_finite_part(&self) -> Option<&'static str> {
        if !self.position_world_m.iter().all(|v| v.is_finite()) {
            Some("position")
        } else if !self.orientation.coords.iter().all(|v| v.is_finite()) {
            Some("orientation")
        } else if !self.twist_body.iter().all(|v| v.is_finite()) {
            Some("velocity")
        } else {
            None
        }
    }
}

/// Time derivative of a [`RigidBodyState`] (quaternion not unit in the RK4 stages).
#[derive(Clone, Copy, Debug)]
struct StateRate {
    position: Vector3<f64>,
    quaternion: Quaternion<f64>,
    twist: Vector6<f64>,
}

/// An RK4 stage's state: like [`RigidBodyState`] with a quaternion that need not be unit.
#[derive(Clone, Copy, Debug)]
struct StageState {
    position: Vector3<f64>,
    quaternion: Quaternion<f64>,
    twist: Vector6<f64>,
}

impl StageState {
    fn advanced(&self, rate: &StateRate, h: f64) -> Self {
        Self {
            position: self.position + rate.position * h,
            quaternion: self.quaternion + rate.quaternion * h,
            twist: self.twist + rate.twist * h,
        }
    }
}

/// The vehicle's equations of motion with every constant precomputed (mass matrix and its
/// inverse, damping, restoring figures). Immutable during a run.
#[derive(Clone, Debug)]
pub struct Dynamics {
    rigid_body_mass: Matrix6<f64>,
    added_mass: Matrix6<f64>,
    inverse_mass: Matrix6<f64>,
    linear_damping: Matrix6<f64>,
    quadratic_damping: Vector6<f64>,
    weight_n: f64,
    buoyancy_n: f64,
    center_of_gravity_m: Vector3<f64>,
    center_of_buoyancy_m: Vector3<f64>,
}

impl Dynamics {
    /// Precomputes the dynamics of a validated `model` (validates it again).
    pub fn new(model: &VehicleModel) -> Result<Self, SimError> {
        model.validate()?;
        let rigid_body_mass = model.rigid_body_mass_matrix();
        let total = rigid_body_mass + model.added_mass;
        let inverse_mass =
            total
                .cholesky()
                .map(|c| c.inverse())
                .ok_or_else(|| SimError::InvalidParameter {
                    name: "inertia, added_mass".to_owned(),
                    value: format!("{:?}", total.as_slice()),
                    rule: "M_RB + M_A must be positive definite".to_owned(),
                })?;
        Ok(Self {
            rigid_body_mass,
            added_mass: model.added_mass,
            inverse_mass,
            linear_damping: model.linear_damping,
            quadratic_damping: model.quadratic_damping,
            weight_n: model.weight_n(),
            buoyancy_n: model.buoyancy_n(),
            center_of_gravity_m: model.center_of_gravity_m,
            center_of_buoyancy_m: model.center_of_buoyancy_m,
        })
    }

    /// The total mass matrix M = M_RB + M_A about the body origin.
    pub fn mass_matrix(&self) -> Matrix6<f64> {
        self.rigid_body_mass + self.added_mass
    }

    /// Gravity and buoyancy as a body wrench `[Fx, Fy, Fz, Tx, Ty, Tz]` (N, N m, body FLU, about
    /// the body origin) at attitude `orientation` (world <- body).
    pub fn restoring_wrench(&self, orientation: &UnitQuaternion<f64>) -> Vector6<f64> {
        let down_body = orientation.inverse_transform_vector(&Vector3::new(0.0, 0.0, -1.0));
        self.restoring_from_down(&down_body)
    }

    fn restoring_from_down(&self, down_body: &Vector3<f64>) -> Vector6<f64> {
        let gravity = down_body * self.weight_n;
        let buoyancy = down_body * -self.buoyancy_n;
        let force = gravity + buoyancy;
        let torque =
            self.center_of_gravity_m.cross(&gravity) + self.center_of_buoyancy_m.cross(&buoyancy);
        Vector6::new(force.x, force.y, force.z, torque.x, torque.y, torque.z)
    }

    /// The body acceleration nu_dot (m/s^2, rad/s^2, body FLU) in `state` under the body wrench
    /// `tau_body` (N, N m, about the body origin) in a world current `current_world_m_s` (ENU).
    pub fn acceleration(
        &self,
        state: &RigidBodyState,
        tau_body: &Vector6<f64>,
        current_world_m_s: &Vector3<f64>,
    ) -> Vector6<f64> {
        let stage = StageState {
            position: state.position_world_m,
            quaternion: *state.orientation.quaternion(),
            twist: state.twist_body,
        };
        self.rate(&stage, tau_body, current_world_m_s).twist
    }

    fn rate(
        &self,
        state: &StageState,
        tau_body: &Vector6<f64>,
        current_world_m_s: &Vector3<f64>,
    ) -> StateRate {
        // The stage quaternion drifts off unit length by O(h^5); use its direction only.
        let attitude = UnitQuaternion::new_normalize(state.quaternion);
        let rotation = attitude.to_rotation_matrix();
        let nu = &state.twist;
        let linear = nu.fixed_rows::<3>(0).into_owned();
        let omega = nu.fixed_rows::<3>(3).into_owned();

        let current_body = rotation.inverse_transform_vector(current_world_m_s);
        let linear_r = linear - current_body;
        let nu_r = Vector6::new(
            linear_r.x, linear_r.y, linear_r.z, omega.x, omega.y, omega.z,
        );

        let down_body = rotation.inverse_transform_vector(&Vector3::new(0.0, 0.0, -1.0));
        let restoring = self.restoring_from_down(&down_body);

        let coriolis_rb = kirchhoff(&(self.rigid_body_mass * nu), &linear, &omega);
        let coriolis_a = kirchhoff(&(self.added_mass * nu_r), &linear_r, &omega);
        let damping = self.linear_damping * nu_r
            + self
                .quadratic_damping
                .component_mul(&nu_r.abs().component_mul(&nu_r));
        let current_rate = -omega.cross(&current_body);
        let added_current = self.added_mass.fixed_columns::<3>(0) * current_rate;

        let rhs = tau_body + restoring - coriolis_rb - coriolis_a - damping + added_current;
        StateRate {
            position: rotation * linear,
            quaternion: state.quaternion * Quaternion::from_imag(omega) * 0.5,
            twist: self.inverse_mass * rhs,
        }
    }

    /// Advances `state` by `h_s` seconds with one classical Runge-Kutta (RK4) step, the body
    /// wrench `tau_body` (N, N m, body FLU) and the world current `current_world_m_s` (ENU,
    /// m/s) held constant over the step; the quaternion is renormalised afterwards.
    ///
    /// A step that would make the state non-finite leaves `state` unchanged and returns
    /// [`SimError::NonFiniteState`] (with `time_s` 0: the caller knows the time).
    pub fn rk4_step(
        &self,
        state: &mut RigidBodyState,
        tau_body: &Vector6<f64>,
        current_world_m_s: &Vector3<f64>,
        h_s: f64,
    ) -> Result<(), SimError> {
        let start = StageState {
            position: state.position_world_m,
            quaternion: *state.orientation.quaternion(),
            twist: state.twist_body,
        };
        let k1 = self.rate(&start, tau_body, current_world_m_s);
        let k2 = self.rate(&start.advanced(&k1, 0.5 * h_s), tau_body, current_world_m_s);
        let k3 = self.rate(&start.advanced(&k2, 0.5 * h_s), tau_body, current_world_m_s);
        let k4 = self.rate(&start.advanced(&k3, h_s), tau_body, current_world_m_s);
        let sixth = h_s / 6.0;
        let position = start.position
            + (k1.position + k2.position * 2.0 + k3.position * 2.0 + k4.position) * sixth;
        let quaternion = start.quaternion
            + (k1.quaternion + k2.quaternion * 2.0 + k3.quaternion * 2.0 + k4.quaternion) * sixth;
        let twist = start.twist + (k1.twist + k2.twist * 2.0 + k3.twist * 2.0 + k4.twist) * sixth;
        let norm = quaternion.norm();
        let next = RigidBodyState {
            position_world_m: position,
            orientation: UnitQuaternion::new_unchecked(quaternion / norm),
            twist_body: twist,
        };
        if !(norm.is_finite() && norm > 0.0) {
            return Err(SimError::NonFiniteState {
                time_s: 0.0,
                what: "orientation",
            });
        }
        if let Some(what) = next.non_finite_part() {
            return Err(SimError::NonFiniteState { time_s: 0.0, what });
        }
        *state = next;
        Ok(())
    }

    /// Mechanical energy (J) in still water: kinetic 1/2 nu^T (M_RB + M_A) nu plus the potential
    /// of gravity at the centre of gravity and buoyancy at the centre of buoyancy
    /// (W z_g - B z_b, world heights). Without thrust and current it never increases.
    pub fn mechanical_energy(&self, state: &RigidBodyState) -> f64 {
        let nu = &state.twist_body;
        let kinetic = 0.5 * nu.dot(&(self.mass_matrix() * nu));
        let z_g = state.position_world_m.z + (state.orientation * self.center_of_gravity_m).z;
        let z_b = state.position_world_m.z + (state.orientation * self.center_of_buoyancy_m).z;
        kinetic + self.weight_n * z_g - self.buoyancy_n * z_b
    }
}

/// C(nu) nu for the Coriolis-centripetal matrix of a mass matrix M (Fossen 2021, Theorem 3.2),
/// given the momentum [p1; p2] = M nu and the velocities v, omega the matrix multiplies.
fn kirchhoff(momentum: &Vector6<f64>, linear: &Vector3<f64>, omega: &Vector3<f64>) -> Vector6<f64> {
    let p1 = momentum.fixed_rows::<3>(0).into_owned();
    let p2 = momentum.fixed_rows::<3>(3).into_owned();
    let force = omega.cross(&p1);
    let torque = linear.cross(&p1) + omega.cross(&p2);
    Vector6::new(force.x, force.y, force.z, torque.x, torque.y, torque.z)
}
