//! Shared test data: Guppy's geometry and mass properties (reference/guppy.md).

#![allow(dead_code)]

use guppy_control::geometry::MotorPose;
use guppy_control::params::{ChassisControllerParams, PidGains};
use nalgebra::{DVector, Vector3, Vector6};

/// Guppy's eight motor poses: x, y, z (m, FLU), phi, theta (deg).
pub const GUPPY_MOTOR_ROWS: [[f64; 5]; 8] = [
    [0.2789, 0.2461, -0.0191, 0.0, -45.0],
    [0.2789, -0.2461, -0.0191, 0.0, 45.0],
    [-0.2789, -0.2461, -0.0191, 0.0, 135.0],
    [-0.2789, 0.2461, -0.0191, 0.0, -135.0],
    [0.290, 0.0, -0.0243, -90.0, 0.0],
    [0.0, -0.2649, -0.0243, -90.0, 0.0],
    [-0.290, 0.0, -0.0243, -90.0, 0.0],
    [0.0, 0.2649, -0.0243, -90.0, 0.0],
];

/// Guppy's motor poses.
pub fn guppy_poses() -> Vec<MotorPose> {
    GUPPY_MOTOR_ROWS
        .iter()
        .map(|r| MotorPose::from_row(*r))
        .collect()
}

/// Guppy's geometry, bounds at 20 V and mass properties (CoB 8 cm above the CM), with simple
/// proportional gains and a 0.1 deadband; validated.
pub fn guppy_params() -> ChassisControllerParams {
    let mut p = ChassisControllerParams::from_motor_poses(
        guppy_poses(),
        DVector::repeat(8, -49.382),
        DVector::repeat(8, 64.23356),
    );
    p.robot_mass = 35.0;
    p.robot_volume = 0.03963;
    p.center_of_buoyancy = Vector3::new(0.0, 0.0, 0.08);
    p.supply_voltage = 20.0;
    p.pid_gains_vel_linear = PidGains::new(100.0, 0.0, 0.0);
    p.pid_gains_vel_angular = PidGains::new(20.0, 0.0, 0.0);
    p.pid_gains_pose_linear = PidGains::new(300.0, 0.0, 0.0);
    p.pid_gains_pose_angular = PidGains::new(100.0, 0.0, 0.0);
    p.pose_lock_deadband = Vector6::repeat(0.1);
    p.validate().expect("valid Guppy parameters");
    p
}
