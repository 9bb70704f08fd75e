//! [`VehicleModel`]: the physical figures of one simulated vehicle (Fossen's M_RB, M_A, D and
//! restoring terms) and the motor poses.
//!
//! Frames: body `base_link` FLU (X forward, Y left, Z up); every position is measured from the
//! body origin (the point whose pose the simulator reports, usually the centre of gravity).
//! Hydrodynamic coefficients are positive magnitudes: Fossen writes added mass as
//! M_A = -diag(X_u_dot, ...) with negative derivatives, here `added_mass` holds the positive
//! matrix M_A itself; `linear_damping` is D_lin and `quadratic_damping` the diagonal of D_quad,
//! so the damping force is -(D_lin nu_r + D_quad |nu_r| nu_r).

use guppy_control::geometry::MotorPose;
use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3, Vector6};

use crate::SimError;

/// Standard gravity (m/s^2), the default for [`VehicleModel::gravity_m_s2`].
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// Relative tolerance for the symmetry of inertia, added-mass and damping matrices.
pub const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// The physical model of one simulated vehicle. Build it directly or from a simulated-vehicle
/// params file ([`crate::SimConfig::from_param_map`]); [`Self::validate`] checks it.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleModel {
    /// Mass m (kg), > 0. Weight W = m g acts at the centre of gravity.
    pub mass_kg: f64,
    /// Displaced volume V (m^3), >= 0. Buoyancy B = rho g V acts at the centre of buoyancy.
    pub volume_m3: f64,
    /// Water density rho (kg/m^3), > 0.
    pub water_density_kg_m3: f64,
    /// Gravitational acceleration g (m/s^2), >= 0; acts along world -Z (ENU).
    pub gravity_m_s2: f64,
    /// Inertia tensor about the centre of gravity, body FLU axes (kg m^2): symmetric, positive
    /// definite, principal moments obeying the triangle inequality.
    pub inertia_cg_kg_m2: Matrix3<f64>,
    /// Centre of gravity r_g from the body origin, body FLU (m).
    pub center_of_gravity_m: Vector3<f64>,
    /// Centre of buoyancy r_b from the body origin, body FLU (m). Above the centre of gravity
    /// (larger z) makes the vehicle self-righting.
    pub center_of_buoyancy_m: Vector3<f64>,
    /// Added-mass matrix M_A (kg, kg m, kg m^2), over `[u, v, w, p, q, r]` in body FLU:
    /// symmetric, positive semi-definite (positive magnitudes, e.g. M_A(0,0) = -X_u_dot).
    pub added_mass: Matrix6<f64>,
    /// Linear damping matrix D_lin over `[u, v, w, p, q, r]` (N s/m, N m s/rad): the force is
    /// -D_lin nu_r. Its symmetric part must be positive semi-definite.
    pub linear_damping: Matrix6<f64>,
    /// Quadratic damping coefficients per axis `[u, v, w, p, q, r]` (N s^2/m^2,
    /// N m s^2/rad^2), each >= 0: the force on axis i is -d_i |nu_r,i| nu_r,i.
    pub quadratic_damping: Vector6<f64>,
    /// Thruster poses (position from the body origin in m, body FLU; phi, theta in degrees;
    /// see [`guppy_control::geometry`]), in motor order m0, m1, ...
    pub motor_poses: Vec<MotorPose>,
}

impl VehicleModel {
    /// Weight W = m g (N).
    pub fn weight_n(&self) -> f64 {
        self.mass_kg * self.gravity_m_s2
    }

    /// Buoyancy B = rho g V (N).
    pub fn buoyancy_n(&self) -> f64 {
        self.water_density_kg_m3 * self.gravity_m_s2 * self.volume_m3
    }

    /// Number of thrusters.
    pub fn motor_count(&self) -> usize {
        self.motor_poses.len()
    }

    /// The rigid-body mass matrix about the body origin (Fossen 2021, eq. 3.44):
    /// M_RB = [m I, -m S(r_g); m S(r_g), I_o] with I_o = I_g - m S(r_g)^2.
    pub fn rigid_body_mass_matrix(&self) -> Matrix6<f64> {
        let m = self.mass_kg;
        let s = skew(&self.center_of_gravity_m);
        let inertia_origin = self.inertia_cg_kg_m2 - m * s * s;
        let mut mrb = Matrix6::zeros();
        mrb.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        mrb.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-m * s));
        mrb.fixed_view_mut::<3, 3>(3, 0).copy_from(&(m * s));
        mrb.fixed_view_mut::<3, 3>(3, 3).copy_from(&inertia_origin);
        mrb
    }

    /// Checks every figure; the error names the field, its value and the rule.
    pub fn validate(&self) -> Result<(), SimError> {
        positive("robot_mass", self.mass_kg)?;
        non_negative("robot_volume", self.volume_m3)?;
        positive("water_density", self.water_density_kg_m3)?;
        non_negative("gravity", self.gravity_m_s2)?;
        finite_all("center_of_gravity", self.center_of_gravity_m.as_slice())?;
        finite_all("center_of_buoyancy", self.center_of_buoyancy_m.as_slice())?;
        self.check_inertia()?;
        finite_all("added_mass", self.added_mass.as_slice())?;
        symmetric("added_mass", self.added_mass.as_slice(), 6)?;
        semi_definite("added_mass", &self.added_mass)?;
        self.check_damping()?;
        self.check_motors()
    }

    /// The inertia about the CG: finite, symmetric, positive definite and physical (its
    /// principal moments obey the triangle inequality).
    fn check_inertia(&self) -> Result<(), SimError> {
        finite_all("inertia", self.inertia_cg_kg_m2.as_slice())?;
        symmetric("inertia", self.inertia_cg_kg_m2.as_slice(), 3)?;
        let moments = SymmetricEigen::new(self.inertia_cg_kg_m2).eigenvalues;
        let mut sorted = [moments[0], moments[1], moments[2]];
        sorted.sort_by(f64::total_cmp);
        let value = || format!("{:?}", self.inertia_cg_kg_m2.as_slice());
        if sorted[0] <= 0.0 {
            return Err(invalid(
                "inertia",
                value(),
                format!("must be positive definite; its principal moments are {sorted:?} kg m^2"),
            ));
        }
        if sorted[0] + sorted[1] < sorted[2] * (1.0 - 1e-9) {
            return Err(invalid(
                "inertia",
                value(),
                format!(
                    "principal moments {sorted:?} kg m^2 break the triangle inequality \
                     (the two smaller must add up to at least the largest): no rigid body \
                     has them"
                ),
            ));
        }
        Ok(())
    }

    /// Linear damping dissipative (its symmetric part semi-definite), quadratic damping
    /// finite and non-negative.
    fn check_damping(&self) -> Result<(), SimError> {
        finite_all("linear_damping", self.linear_damping.as_slice())?;
        let symmetric_part = (self.linear_damping + self.linear_damping.transpose()) * 0.5;
        semi_definite("linear_damping (its symmetric part)", &symmetric_part)?;
        for (axis, value) in self.quadratic_damping.iter().enumerate() {
            if !(value.is_finite() && *value >= 0.0) {
                return Err(invalid(
                    "quadratic_damping",
                    format!("{:?}", self.quadratic_damping.as_slice()),
                    format!("entry {axis} is {value}: each must be finite and >= 0"),
                ));
            }
        }
        Ok(())
    }

    /// At least one motor, every pose finite.
    fn check_motors(&self) -> Result<(), SimError> {
        if self.motor_poses.is_empty() {
            return Err(invalid(
                "motor_positions",
                "[]".to_owned(),
                "the vehicle needs at least one motor".to_owned(),
            ));
        }
        for (motor, pose) in self.motor_poses.iter().enumerate() {
            let row = [
                pose.position_m.x,
                pose.position_m.y,
                pose.position_m.z,
                pose.phi_deg,
                pose.theta_deg,
            ];
            if row.iter().any(|v| !v.is_finite()) {
                return Err(invalid(
                    "motor_positions",
                    format!("{row:?}"),
                    format!("motor {motor}'s pose must be finite"),
                ));
            }
        }
        Ok(())
    }
}

/// The skew-symmetric cross-product matrix S(a): S(a) b = a x b.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

fn invalid(name: &str, value: String, rule: String) -> SimError {
    SimError::InvalidParameter {
        name: name.to_owned(),
        value,
        rule,
    }
}

fn positive(name: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            name,
            format!("{value:?}"),
            "must be finite and > 0".to_owned(),
        ))
    }
}

fn non_negative(name: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            name,
            format!("{value:?}"),
            "must be finite and >= 0".to_owned(),
        ))
    }
}

fn finite_all(name: &str, values: &[f64]) -> Result<(), SimError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(invalid(
            name,
            format!("{values:?}"),
            "every entry must be finite".to_owned(),
        ))
    }
}

/// `values` is an n x n column-major matrix.
fn symmetric(name: &str, values: &[f64], n: usize) -> Result<(), SimError> {
    let scale = values.iter().fold(1.0_f64, |acc, v| acc.max(v.abs()));
    for row in 0..n {
        for col in row + 1..n {
            let (a, b) = (values[col * n + row], values[row * n + col]);
            if (a - b).abs() > SYMMETRY_TOLERANCE * scale {
                return Err(invalid(
                    name,
                    format!("{values:?}"),
                    format!(
                        "must be symmetric: entry ({row}, {col}) is {a}, ({col}, {row}) is {b}"
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn semi_definite(name: &str, matrix: &Matrix6<f64>) -> Result<(), SimError> {
    let symmetric = (matrix + matrix.transpose()) * 0.5;
    let eigenvalues = SymmetricEigen::new(symmetric).eigenvalues;
    let scale = matrix.iter().fold(1.0_f64, |acc, v| acc.max(v.abs()));
    let smallest = eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
    if smallest < -1e-9 * scale {
        return Err(invalid(
            name,
            format!("{:?}", matrix.as_slice()),
            format!("must be positive semi-definite; its smallest eigenvalue is {smallest}"),
        ));
    }
    Ok(())
}
