//! `ChassisControllerParams` built in code and checked by `validate()`: defaults, crossed
//! bounds, lengths, the control period, poses that disagree with the coefficients, no motors,
//! and lambda: a warning with the delivered fraction above A'WA's weakest eigenvalue, an error
//! only where the allocation means nothing.
//! (Reading a parameter map is the configuration crate's and is tested there.)

mod common;

use common::{guppy_params, guppy_poses};
use guppy_control::allocation::Allocator;
use guppy_control::params::{ChassisControllerParams, ParamError, ParamWarning};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector6};

#[test]
fn new_fills_defaults_and_validate_checks_it() {
    let coefficients = Matrix6xX::from_fn(6, |row, col| if row == col { 1.0 } else { 0.0 });
    let params = ChassisControllerParams::new(
        coefficients,
        DVector::repeat(6, -1.0),
        DVector::repeat(6, 1.0),
    );
    assert_eq!(params.motor_count(), 6);
    assert!(params.validate().expect("valid").is_empty());

    let mut crossed = params.clone();
    crossed.motor_upper_bounds[1] = -2.0;
    assert!(matches!(
        crossed.validate(),
        Err(ParamError::BoundsCrossed { motor: 1, .. })
    ));

    let mut short = params.clone();
    short.motor_lower_bounds = DVector::repeat(5, -1.0);
    let error = short.validate().expect_err("length mismatch");
    assert!(
        error
            .to_string()
            .contains("motor_lower_bounds has 5 entries, expected 6")
    );

    let mut stopped = params;
    stopped.dt_us = 0;
    assert!(matches!(
        stopped.validate(),
        Err(ParamError::OutOfRange { .. })
    ));
}

#[test]
fn coefficients_that_disagree_with_the_poses_are_rejected() {
    let mut params = ChassisControllerParams::from_motor_poses(
        guppy_poses(),
        DVector::repeat(8, -49.0),
        DVector::repeat(8, 64.0),
    );
    assert!(params.validate().expect("valid").is_empty());
    params.motor_coefficients[(5, 3)] += 0.01;
    let error = params.validate().expect_err("inconsistent");
    assert!(matches!(
        error,
        ParamError::InconsistentGeometry {
            motor: 3,
            axis: "Tz",
            ..
        }
    ));
}

#[test]
fn empty_programmatic_geometry_is_rejected() {
    let params =
        ChassisControllerParams::new(Matrix6xX::zeros(0), DVector::zeros(0), DVector::zeros(0));
    assert!(matches!(
        params.validate(),
        Err(ParamError::MotorCount { count: 0, .. })
    ));
}

/// The smallest non-zero eigenvalue of A'WA.
fn weakest_eigenvalue(params: &ChassisControllerParams) -> f64 {
    let a = &params.motor_coefficients;
    let gram: DMatrix<f64> = a.transpose() * params.axis_weight_matrix * a;
    let eigenvalues = gram.symmetric_eigenvalues();
    let largest = eigenvalues.max();
    eigenvalues
        .iter()
        .copied()
        .filter(|&mu| mu > 1e-9 * largest)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn lambda_above_the_weakest_eigenvalue_warns_with_the_fraction_the_allocator_delivers() {
    let mut params = guppy_params();
    params.thrust_regularization = 3.0 * weakest_eigenvalue(&params);
    let warnings = params.validate().expect("a warning, not an error");
    let (delivered, direction) = warnings
        .iter()
        .find_map(|warning| match warning {
            ParamWarning::WeakAxisRegularization {
                delivered,
                direction,
                ..
            } => Some((*delivered, *direction)),
            _ => None,
        })
        .expect("the weak-axis warning");
    assert!(
        (delivered - 0.25).abs() < 1e-9,
        "mu / (mu + 3 mu) = 1/4, not {delivered}"
    );
    let text = warnings
        .iter()
        .map(ToString::to_string)
        .find(|text| text.starts_with("thrust_regularization"))
        .expect("printed");
    assert!(text.contains("25.0 %"), "{text}");

    // The allocator delivers that fraction of a small wrench along that direction.
    let mut allocator = Allocator::new(
        &params.motor_coefficients,
        &params.axis_weight_matrix,
        params.thrust_regularization,
        params.motor_lower_bounds.as_slice(),
        params.motor_upper_bounds.as_slice(),
    )
    .expect("allocator");
    let wrench: Vector6<f64> = direction * 0.5;
    let achieved = allocator.solve(&wrench).achieved;
    let fraction = achieved.dot(&direction) / 0.5;
    assert!(
        (fraction - delivered).abs() < 1e-6,
        "{fraction} vs {delivered}"
    );

    // At the weakest eigenvalue itself (half delivered) there is no warning.
    params.thrust_regularization = weakest_eigenvalue(&params);
    let warnings = params.validate().expect("valid");
    assert!(
        !warnings
            .iter()
            .any(|w| matches!(w, ParamWarning::WeakAxisRegularization { .. })),
        "{warnings:?}"
    );
}

#[test]
fn lambda_that_makes_the_allocation_meaningless_is_an_error() {
    for (lambda, rule) in [
        (-0.1, "is negative"),
        (f64::NAN, "is not finite"),
        (f64::INFINITY, "is not finite"),
        (1e308, "less than 1 %"),
    ] {
        let mut params = guppy_params();
        params.thrust_regularization = lambda;
        let message = params.validate().expect_err("refused").to_string();
        assert!(message.starts_with("thrust_regularization"), "{message}");
        assert!(message.contains(rule), "{lambda}: {message}");
    }
}

#[test]
fn the_table_is_consistent() {
    use guppy_control::params::spec::{Length, Value};
    use guppy_control::params::table::{CONTROLLER, KNOWN};
    for (index, spec) in CONTROLLER.iter().enumerate() {
        assert_eq!(KNOWN[index], spec.name);
        assert_eq!(
            KNOWN.iter().filter(|name| **name == spec.name).count(),
            1,
            "{} declared twice",
            spec.name
        );
        if let Value::Reals {
            length: Length::Fixed(count, _),
            default: Some(default),
            ..
        } = &spec.value
        {
            assert_eq!(default.len(), *count, "{}: default length", spec.name);
        }
    }
    // new() fills in every default, and the defaults are valid together.
    let coefficients = Matrix6xX::from_fn(6, |row, col| if row == col { 1.0 } else { 0.0 });
    let params = ChassisControllerParams::new(
        coefficients,
        DVector::repeat(6, -1.0),
        DVector::repeat(6, 1.0),
    );
    assert_eq!(params.thrust_regularization, 0.1);
    assert_eq!(params.water_density, 1000.0);
    assert_eq!(params.drag_areas, Vector6::repeat(1.0));
    assert_eq!(params.dt_us, 1000);
    params.validate().expect("the defaults are valid");
}
