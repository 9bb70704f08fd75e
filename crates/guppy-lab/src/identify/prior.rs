//! The prior model when no simulated-vehicle file is given: what the controller's params
//! know (mass, volume, centre of buoyancy, motor poses, supply voltage) and generic figures
//! for the rest.

use guppy_control::params::ChassisControllerParams;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use super::IdentifyError;
use guppy_sim::SimConfig;
use guppy_sim::current::CurrentSettings;
use guppy_sim::model::VehicleModel;
use guppy_sim::odometry::OdometrySettings;
use guppy_sim::simulator::DEFAULT_PHYSICS_RATE_HZ;
use guppy_sim::thrusters::ThrusterSettings;

/// A prior from the controller's `params`: their mass, volume, water density, gravity,
/// centre of buoyancy (centre of gravity at the origin), motor poses and supply voltage; the
/// inertia of a uniform cube of the displaced volume (m a^2 / 6 with a = V^(1/3)); no added
/// mass or damping; the simulator's default thrusters, odometry and still water.
pub fn prior_from_params(params: &ChassisControllerParams) -> Result<SimConfig, IdentifyError> {
    let poses = params
        .motor_poses
        .clone()
        .ok_or(IdentifyError::InvalidOption {
            name: "params",
            value: "motor_coefficients".to_owned(),
            rule: "the model file needs motor_positions: give them in the params, or a prior \
               model (--prior)",
        })?;
    let side = params.robot_volume.max(1e-6).cbrt();
    let moment = params.robot_mass * side * side / 6.0;
    let vehicle = VehicleModel {
        mass_kg: params.robot_mass,
        volume_m3: params.robot_volume,
        water_density_kg_m3: params.water_density,
        gravity_m_s2: params.gravity,
        inertia_cg_kg_m2: Matrix3::from_diagonal_element(moment),
        center_of_gravity_m: Vector3::zeros(),
        center_of_buoyancy_m: params.center_of_buoyancy,
        added_mass: Matrix6::zeros(),
        linear_damping: Matrix6::zeros(),
        quadratic_damping: Vector6::zeros(),
        motor_poses: poses,
    };
    let config = SimConfig {
        vehicle,
        thrusters: ThrusterSettings {
            supply_voltage_v: params.supply_voltage,
            ..ThrusterSettings::default()
        },
        thruster_faults: Vec::new(),
        current: CurrentSettings::default(),
        odometry: OdometrySettings::default(),
        sensors: Default::default(),
        physics_rate_hz: DEFAULT_PHYSICS_RATE_HZ,
        seed: 0,
    };
    config.validate()?;
    Ok(config)
}
