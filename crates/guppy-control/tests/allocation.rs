//! Property tests of the exact allocator against exhaustive active-set enumeration.

use guppy_control::allocation::enumeration::{qp_terms, solve_by_enumeration};
use guppy_control::allocation::{AllocationStatus, Allocator, BoundState};
use nalgebra::{Matrix6, Matrix6xX, Vector6};
use proptest::prelude::*;

/// One random allocation problem with a sequence of wrenches (so warm starts are exercised).
#[derive(Debug, Clone)]
struct Problem {
    coefficients: Matrix6xX<f64>,
    weights: Matrix6<f64>,
    regularization: f64,
    lower: Vec<f64>,
    upper: Vec<f64>,
    wrenches: Vec<Vector6<f64>>,
}

fn problem() -> impl Strategy<Value = Problem> {
    (3usize..=10).prop_flat_map(|n| {
        (
            prop::collection::vec(-1.0..1.0f64, 6 * n),
            prop::collection::vec(prop_oneof![1 => Just(0.0), 9 => -2.0..1.0f64], 6),
            -3.0..1.0f64,
            prop::collection::vec(
                (
                    -60.0..30.0f64,
                    prop_oneof![1 => Just(0.0), 9 => 0.5..90.0f64],
                ),
                n,
            ),
            prop::collection::vec(
                (prop::array::uniform6(-150.0..150.0f64), any::<bool>()),
                1..6,
            ),
        )
            .prop_map(
                move |(entries, log_weights, log_lambda, bounds, wrenches)| {
                    let coefficients = Matrix6xX::from_column_slice(&entries);
                    let weights = Matrix6::from_diagonal(&Vector6::from_iterator(
                        log_weights
                            .iter()
                            .map(|&w| if w == 0.0 { 0.0 } else { 10f64.powf(w) }),
                    ));
                    let lower: Vec<f64> = bounds.iter().map(|(lo, _)| *lo).collect();
                    let upper: Vec<f64> = bounds.iter().map(|(lo, width)| lo + width).collect();
                    // Each wrench is either fresh or a small step from the previous one, as in a
                    // control loop.
                    let mut sequence: Vec<Vector6<f64>> = Vec::new();
                    for (values, small_step) in wrenches {
                        let fresh = Vector6::from(values);
                        let next = match sequence.last() {
                            Some(previous) if small_step => previous + fresh * 0.02,
                            _ => fresh,
                        };
                        sequence.push(next);
                    }
                    Problem {
                        coefficients,
                        weights,
                        regularization: 10f64.powf(log_lambda),
                        lower,
                        upper,
                        wrenches: sequence,
                    }
                },
            )
    })
}

fn max_abs(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(0.0, |m, v| m.max(v.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    /// The allocator's answer equals the best face found by trying all 3^N of them, to 1e-9
    /// relative, over sequences of wrenches (warm starts carry over between them).
    #[test]
    fn matches_exhaustive_enumeration(p in problem()) {
        let mut allocator = Allocator::new(
            &p.coefficients, &p.weights, p.regularization, &p.lower, &p.upper,
        ).expect("a positive lambda makes H positive definite");
        for wrench in &p.wrenches {
            let result = allocator.solve(wrench);
            prop_assert_eq!(result.status, AllocationStatus::Optimal);
            let (h, g) = qp_terms(&p.coefficients, &p.weights, p.regularization, wrench);
            let truth = solve_by_enumeration(&h, &g, &p.lower, &p.upper)
                .expect("some face is feasible");
            let scale = max_abs(truth.iter().copied()).max(1.0);
            let error = max_abs(result.thrust().iter().zip(truth.iter()).map(|(a, b)| a - b));
            prop_assert!(error <= 1e-9 * scale,
                "error {error:e} (scale {scale}) thrust {:?} truth {:?}", result.thrust(), truth);
            for (i, &x) in result.thrust().iter().enumerate() {
                prop_assert!(x >= p.lower[i] && x <= p.upper[i], "motor {i} out of bounds");
            }
            let kkt = allocator.kkt_violation(wrench, result.thrust());
            prop_assert!(kkt <= 1e-10, "KKT violation {kkt:e}");
        }
    }

    /// The reported achieved wrench and residual are A x and s - A x, the saturated motors are
    /// exactly those reported on a bound, and those sit on it.
    #[test]
    fn reports_are_consistent(p in problem()) {
        let mut allocator = Allocator::new(
            &p.coefficients, &p.weights, p.regularization, &p.lower, &p.upper,
        ).expect("positive definite");
        for wrench in &p.wrenches {
            let result = allocator.solve(wrench);
            let x = nalgebra::DVector::from_column_slice(result.thrust());
            let achieved = &p.coefficients * x;
            for axis in 0..6 {
                prop_assert!((achieved[axis] - result.achieved[axis]).abs() <= 1e-9 * (1.0 + achieved[axis].abs()));
                prop_assert!((wrench[axis] - achieved[axis] - result.residual[axis]).abs() <= 1e-9 * (1.0 + wrench[axis].abs()));
            }
            for (i, state) in result.bound_state().iter().enumerate() {
                match state {
                    BoundState::Lower => prop_assert_eq!(result.thrust()[i], p.lower[i]),
                    BoundState::Upper => prop_assert_eq!(result.thrust()[i], p.upper[i]),
                    BoundState::Fixed => {
                        prop_assert_eq!(p.lower[i], p.upper[i]);
                        prop_assert_eq!(result.thrust()[i], p.lower[i]);
                    }
                    BoundState::Free => {}
                }
            }
            let saturated: Vec<usize> = result.saturated().collect();
            let on_bound: Vec<usize> = result.bound_state().iter().enumerate()
                .filter(|(_, s)| matches!(s, BoundState::Lower | BoundState::Upper))
                .map(|(i, _)| i).collect();
            prop_assert_eq!(saturated, on_bound);

            // The saturation loss: zero unless a motor saturates; without fixed motors, the
            // wrench of the unconstrained optimum minus the achieved one.
            let loss = allocator.saturation_loss(wrench, &result);
            if !result.any_saturated() {
                prop_assert_eq!(loss, Vector6::zeros());
            } else if p.lower.iter().zip(&p.upper).all(|(lo, hi)| lo < hi) {
                let free = nalgebra::DVector::from_column_slice(
                    &allocator.unconstrained(wrench)[..p.lower.len()],
                );
                let expected = &p.coefficients * free - result.achieved;
                prop_assert!((loss - expected).amax() <= 1e-9 * (1.0 + expected.amax()));
            }
        }
    }
}
