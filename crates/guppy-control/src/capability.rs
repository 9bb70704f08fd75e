//! The largest pure wrench along one body axis within the thrust box, a small linear program:
//! the core needs it to derive the command shaping's acceleration limits when the parameters
//! change (never per tick); `guppy check`'s capability table (guppy-design) prints it.
//!
//! Wrenches are body FLU `[Fx, Fy, Fz, Tx, Ty, Tz]` in N and N m, about the body origin.

use microlp::{ComparisonOp, OptimizationDirection, Problem};
use nalgebra::Matrix6xX;

/// Which way along an axis [`pure_axis_extreme`] looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// The largest positive value.
    Positive,
    /// The most negative value.
    Negative,
}

/// The largest wrench along one axis with the other five at zero, within the thrust box:
/// `max t` (or `min t`) subject to `A x = t e_axis`, `lower <= x <= upper` (thrusts in N).
/// `None` when no thrusts inside the box produce a pure wrench along that axis.
pub fn pure_axis_extreme(
    coefficients: &Matrix6xX<f64>,
    lower: &[f64],
    upper: &[f64],
    axis: usize,
    direction: Direction,
) -> Option<f64> {
    let mut problem = Problem::new(match direction {
        Direction::Positive => OptimizationDirection::Maximize,
        Direction::Negative => OptimizationDirection::Minimize,
    });
    let thrusts: Vec<_> = (0..coefficients.ncols())
        .map(|i| problem.add_var(0.0, (lower[i], upper[i])))
        .collect();
    let t = problem.add_var(1.0, (f64::NEG_INFINITY, f64::INFINITY));
    // Entries below this are round-off of the geometry, not lever arms.
    let negligible = 1e-12 * coefficients.amax().max(1.0);
    for row in 0..6 {
        let mut terms: Vec<_> = thrusts
            .iter()
            .enumerate()
            .filter(|(i, _)| coefficients[(row, *i)].abs() > negligible)
            .map(|(i, var)| (*var, coefficients[(row, i)]))
            .collect();
        if row == axis {
            terms.push((t, -1.0));
        }
        problem.add_constraint(&terms, ComparisonOp::Eq, 0.0);
    }
    let solution = problem.solve().ok()?.into_solution().ok()?;
    Some(solution.var_value(t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector6;

    /// Two motors along +x at y = +-0.5, thrust in [-4, 10] N: pure Fx reaches 2 x 10 N forward
    /// and 2 x 4 N back. Pure yaw needs x0 + x1 = 0, so Tz = 0.5 (x1 - x0) = x1 with |x1| <= 4:
    /// +-4 N m.
    #[test]
    fn pure_axis_extremes_by_hand() {
        let a = Matrix6xX::from_columns(&[
            Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, -0.5),
            Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.5),
        ]);
        let (lower, upper) = ([-4.0, -4.0], [10.0, 10.0]);
        let max = |axis| pure_axis_extreme(&a, &lower, &upper, axis, Direction::Positive);
        let min = |axis| pure_axis_extreme(&a, &lower, &upper, axis, Direction::Negative);
        assert!((max(0).expect("feasible") - 20.0).abs() < 1e-9);
        assert!((min(0).expect("feasible") + 8.0).abs() < 1e-9);
        assert!((max(5).expect("feasible") - 4.0).abs() < 1e-9);
        assert!((min(5).expect("feasible") + 4.0).abs() < 1e-9);
        assert!(max(2).expect("feasible").abs() < 1e-9, "no Fz authority");
        // Bounds that exclude zero: no pure Tz is possible at all.
        assert_eq!(
            pure_axis_extreme(&a, &[1.0, 2.0], &[1.5, 3.0], 5, Direction::Positive),
            None
        );
    }
}
