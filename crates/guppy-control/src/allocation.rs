//! Exact thrust allocation: a box-constrained weighted least-squares problem solved as a QP.
//!
//! Every tick the controller asks for a body wrench `s` (`[Fx, Fy, Fz, Tx, Ty, Tz]`, N and N m,
//! body FLU frame) and the allocator returns motor thrusts `x` (N) that solve
//!
//! ```text
//! minimise 1/2 x'Hx + g'x   subject to   lower <= x <= upper
//! H = A'WA + lambda I,      g = -A'Ws
//! ```
//!
//! which is `min 1/2 |A x - s|_W^2 + lambda/2 |x|^2` over the thrust box. `A` is the 6 x N motor
//! coefficient matrix, `W` the axis weight matrix and `lambda` the thrust regularisation that
//! stops opposed thrusters from fighting.
//!
//! # Method
//! A primal active-set method on the box, using `H^-1` (computed once, at construction) and the
//! Schur complement of the constraints that are active: with the set `B` of motors held on a
//! bound at values `b`, the minimiser is `x = x_u + H^-1[:, B] mu` with `x_u = -H^-1 g` (the
//! unconstrained minimiser, one 6-column product `P s` with `P = H^-1 A'W`) and
//! `H^-1[B, B] mu = b - x_u[B]`. The multipliers `mu` are the objective's gradient on `B`; a
//! motor on its lower bound must have `mu >= 0`, one on its upper bound `mu <= 0`.
//!
//! The iterate is always feasible and every step lowers the objective, so the method ends at the
//! unique optimum (H is positive definite) where the KKT conditions hold to round-off; the
//! iteration count is bounded and the answer is always inside the box and finite.
//!
//! Each solve starts from the cheaper of two points: the unconstrained minimiser clamped to the
//! box (a cold start), or the previous tick's active set (a warm start). When nothing saturates,
//! a solve is one 6 x N product and N comparisons.
//!
//! [`Allocator::solve`] does not touch the heap; all state lives in fixed-size arrays of
//! [`MAX_MOTORS`].

pub mod enumeration;

use crate::MAX_MOTORS;
use crate::params::ChassisControllerParams;
use nalgebra::{DMatrix, Matrix6, Matrix6xX, MatrixXx6, Vector6};

const M: usize = MAX_MOTORS;

/// The allocation problem's `H = A'WA + lambda I` (N x N for N motors) and `A'W` (N x 6), from
/// the 6 x N motor coefficients `A` (body FLU, columns in
/// N and N m per N), the 6 x 6 axis weights `W` and the thrust regularisation `lambda`. The one
/// place H is built: the allocator, its enumeration reference, validation and `guppy check`'s
/// analysis all use it, so they all mean the same problem.
#[must_use]
pub fn hessian(
    coefficients: &Matrix6xX<f64>,
    weights: &Matrix6<f64>,
    regularization: f64,
) -> (DMatrix<f64>, MatrixXx6<f64>) {
    let n = coefficients.ncols();
    let a_t_w = coefficients.transpose() * weights;
    let hessian = &a_t_w * coefficients + DMatrix::identity(n, n) * regularization;
    (hessian, a_t_w)
}

/// Relative tolerance on the sign of a multiplier: below it a bound is treated as weakly active
/// (a degenerate vertex) and kept, so round-off cannot make the method cycle.
const MULTIPLIER_TOLERANCE: f64 = 1e-11;

/// Where a motor sits in the active set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BoundState {
    /// Strictly between its bounds (or held there by no constraint).
    #[default]
    Free,
    /// Held at its lower bound.
    Lower,
    /// Held at its upper bound.
    Upper,
    /// Held at its equal lower and upper bounds (e.g. a disabled motor at 0 N). Reported by
    /// [`Allocation::bound_state`]; not a saturation.
    Fixed,
}

/// How a solve ended. The thrusts are inside the box and finite in every case.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AllocationStatus {
    /// The KKT conditions hold: the thrusts are the exact optimum (to round-off).
    Optimal,
    /// The iteration limit was reached; the thrusts are the last feasible iterate, which is no
    /// worse than the start point but may not be optimal.
    MaxIterations,
    /// A Schur complement lost positive definiteness to round-off; the thrusts are the last
    /// feasible iterate.
    NumericalError,
    /// The wrench had a non-finite entry; the thrusts are zero clamped into the box.
    InvalidInput,
    /// No allocation ran (controller disabled or faulted); every thrust is zero.
    Idle,
}

/// Which start point a solve used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartPoint {
    /// The unconstrained minimiser was inside the box: no active set was needed.
    Unconstrained,
    /// The unconstrained minimiser clamped to the box.
    Cold,
    /// The previous solve's active set.
    Warm,
}

/// Result of one allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocation {
    motor_count: usize,
    thrust_n: [f64; M],
    bound_state: [BoundState; M],
    /// Wrench the thrusts produce, `A x` (N, N m, body FLU).
    pub achieved: Vector6<f64>,
    /// Desired minus achieved wrench, `s - A x` (N, N m, body FLU).
    pub residual: Vector6<f64>,
    /// Active-set subproblems solved (1 when nothing saturates).
    pub iterations: u32,
    /// How the solve ended.
    pub status: AllocationStatus,
    /// Which start point was used.
    pub start: StartPoint,
}

impl Allocation {
    /// Zero thrust on every motor, regardless of the bounds: what a disabled or faulted
    /// controller commands.
    pub fn idle(motor_count: usize) -> Self {
        Self {
            motor_count: motor_count.min(M),
            thrust_n: [0.0; M],
            bound_state: [BoundState::Free; M],
            achieved: Vector6::zeros(),
            residual: Vector6::zeros(),
            iterations: 0,
            status: AllocationStatus::Idle,
            start: StartPoint::Cold,
        }
    }

    /// Motor thrusts in Newtons, one per motor in the coefficient matrix's column order.
    pub fn thrust(&self) -> &[f64] {
        &self.thrust_n[..self.motor_count]
    }

    /// Where each motor ended: free, held on its lower or upper bound, or fixed.
    pub fn bound_state(&self) -> &[BoundState] {
        &self.bound_state[..self.motor_count]
    }

    /// Indices of the saturated motors: held on their lower or upper bound (fixed motors are
    /// not counted).
    pub fn saturated(&self) -> impl Iterator<Item = usize> + '_ {
        self.bound_state()
            .iter()
            .enumerate()
            .filter(|(_, state)| matches!(state, BoundState::Lower | BoundState::Upper))
            .map(|(motor, _)| motor)
    }

    /// True when at least one motor is saturated.
    pub fn any_saturated(&self) -> bool {
        self.saturated().next().is_some()
    }
}

/// Why an allocator could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AllocationError {
    /// The motor count is 0 or above [`MAX_MOTORS`].
    #[error("motor count {count} is outside 1..={MAX_MOTORS}")]
    MotorCount {
        /// Number of columns of the coefficient matrix.
        count: usize,
    },
    /// A bound vector does not have one entry per motor.
    #[error("{which} bounds have {found} entries but there are {expected} motors")]
    BoundLength {
        /// "lower" or "upper".
        which: &'static str,
        /// Number of motors.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// A bound is NaN or infinite, or the lower bound is above the upper.
    #[error(
        "motor {motor} bounds [{lower}, {upper}] are not a finite interval with lower <= upper"
    )]
    InvalidBounds {
        /// Motor index.
        motor: usize,
        /// Lower bound (N).
        lower: f64,
        /// Upper bound (N).
        upper: f64,
    },
    /// The problem data contain a non-finite number.
    #[error("{what} contains a non-finite value")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// `H = A'WA + lambda I` is not positive definite, so the optimum is not unique.
    #[error(
        "H = A'WA + lambda I is not positive definite (lambda = {regularization}); \
         a positive thrust regularisation makes it so"
    )]
    NotPositiveDefinite {
        /// The lambda used.
        regularization: f64,
    },
}

/// The exact box-QP thrust allocator. Build it once from the vehicle's data; call
/// [`Allocator::solve`] every tick.
#[derive(Clone, Debug)]
pub struct Allocator {
    motor_count: usize,
    /// A, row = wrench axis, column = motor.
    coefficients: [[f64; M]; 6],
    /// A'W, row = motor: g = -A'W s.
    a_t_w: [[f64; 6]; M],
    /// P = H^-1 A'W, row = motor: the unconstrained minimiser is P s.
    unconstrained_gain: [[f64; 6]; M],
    hessian: [[f64; M]; M],
    hessian_inverse: [[f64; M]; M],
    /// Largest absolute row sum of H, to scale tolerances.
    hessian_norm: f64,
    lower: [f64; M],
    upper: [f64; M],
    max_iterations: u32,
    /// The active set the previous solve ended with.
    warm_state: [BoundState; M],
    /// Whether the previous solve ended on the active set of its cold start. While cold
    /// starts are right, trying the warm start too only costs time.
    cold_start_sufficed: bool,
}

/// Scratch data of one solve, on the stack.
struct Work {
    x: [f64; M],
    state: [BoundState; M],
    /// Unconstrained minimiser x_u = -H^-1 g.
    x_unconstrained: [f64; M],
    g: [f64; M],
    /// Solution of the subproblem on the current active set.
    x_sub: [f64; M],
    /// Multipliers of the active bounds, indexed by motor (0 for free motors).
    multiplier: [f64; M],
    /// The active set of the cold start.
    cold_state: [BoundState; M],
}

/// The problem's figures checked before anything is built from them: the motor count
/// (1..=16) and every coefficient, weight and lambda finite. Returns the motor count.
fn check_problem(
    coefficients: &Matrix6xX<f64>,
    weights: &Matrix6<f64>,
    regularization: f64,
) -> Result<usize, AllocationError> {
    let n = coefficients.ncols();
    if n == 0 || n > M {
        return Err(AllocationError::MotorCount { count: n });
    }
    let non_finite = |what| Err(AllocationError::NonFinite { what });
    if coefficients.iter().any(|v| !v.is_finite()) {
        return non_finite("the motor coefficient matrix");
    }
    if weights.iter().any(|v| !v.is_finite()) {
        return non_finite("the axis weight matrix");
    }
    if !regularization.is_finite() {
        return non_finite("the thrust regularisation");
    }
    Ok(n)
}

impl Allocator {
    /// Builds the allocator for `min 1/2 |A x - s|_W^2 + lambda/2 |x|^2, lower <= x <= upper`.
    ///
    /// `coefficients` is the 6 x N motor coefficient matrix, `weights` the 6 x 6 axis weight
    /// matrix (symmetric positive semi-definite), `regularization` the lambda of H, and
    /// `lower`/`upper` the thrust bounds in Newtons (a motor with equal bounds is held there).
    pub fn new(
        coefficients: &Matrix6xX<f64>,
        weights: &Matrix6<f64>,
        regularization: f64,
        lower: &[f64],
        upper: &[f64],
    ) -> Result<Self, AllocationError> {
        let n = check_problem(coefficients, weights, regularization)?;
        let (hessian, a_t_w) = hessian(coefficients, weights, regularization);
        let hessian = (&hessian + hessian.transpose()) * 0.5;
        let cholesky = hessian
            .clone()
            .cholesky()
            .ok_or(AllocationError::NotPositiveDefinite { regularization })?;
        let hessian_inverse = cholesky.inverse();
        let gain = &hessian_inverse * &a_t_w;
        if hessian_inverse.iter().any(|v| !v.is_finite()) {
            return Err(AllocationError::NotPositiveDefinite { regularization });
        }

        let mut allocator = Self {
            motor_count: n,
            coefficients: [[0.0; M]; 6],
            a_t_w: [[0.0; 6]; M],
            unconstrained_gain: [[0.0; 6]; M],
            hessian: [[0.0; M]; M],
            hessian_inverse: [[0.0; M]; M],
            hessian_norm: 0.0,
            lower: [0.0; M],
            upper: [0.0; M],
            max_iterations: 8 * n as u32 + 16,
            warm_state: [BoundState::Free; M],
            cold_start_sufficed: true,
        };
        for axis in 0..6 {
            for motor in 0..n {
                allocator.coefficients[axis][motor] = coefficients[(axis, motor)];
                allocator.a_t_w[motor][axis] = a_t_w[(motor, axis)];
                allocator.unconstrained_gain[motor][axis] = gain[(motor, axis)];
            }
        }
        for i in 0..n {
            for j in 0..n {
                allocator.hessian[i][j] = hessian[(i, j)];
                allocator.hessian_inverse[i][j] = hessian_inverse[(i, j)];
            }
            allocator.hessian_norm = allocator
                .hessian_norm
                .max(hessian.row(i).iter().map(|v| v.abs()).sum());
        }
        allocator.set_bounds(lower, upper)?;
        Ok(allocator)
    }

    /// Builds the allocator of a validated parameter set: its coefficient matrix, axis weights,
    /// thrust regularisation and motor bounds.
    pub fn from_params(params: &ChassisControllerParams) -> Result<Self, AllocationError> {
        Self::new(
            &params.motor_coefficients,
            &params.axis_weight_matrix,
            params.thrust_regularization,
            params.motor_lower_bounds.as_slice(),
            params.motor_upper_bounds.as_slice(),
        )
    }

    /// The allocator of `params` as the controller runs it: the motors of
    /// `params.disabled_motors` held at 0 N (both bounds zero), the others taking over their
    /// share (`guppy alloc` and `guppy bench` answer what the vehicle would do).
    pub fn from_params_as_run(params: &ChassisControllerParams) -> Result<Self, AllocationError> {
        let mut allocator = Self::from_params(params)?;
        if params.disabled_motors.is_empty() {
            return Ok(allocator);
        }
        let held = |bounds: &[f64]| -> Vec<f64> {
            let kept = |(i, &b): (usize, &f64)| {
                if params.disabled_motors.contains(&i) {
                    0.0
                } else {
                    b
                }
            };
            bounds.iter().enumerate().map(kept).collect()
        };
        let lower = held(params.motor_lower_bounds.as_slice());
        let upper = held(params.motor_upper_bounds.as_slice());
        allocator.set_bounds(&lower, &upper)?;
        Ok(allocator)
    }

    /// Number of motors N.
    pub fn motor_count(&self) -> usize {
        self.motor_count
    }

    /// Lower thrust bounds (N).
    pub fn lower_bounds(&self) -> &[f64] {
        &self.lower[..self.motor_count]
    }

    /// Upper thrust bounds (N).
    pub fn upper_bounds(&self) -> &[f64] {
        &self.upper[..self.motor_count]
    }

    /// Replaces the thrust bounds (N), for example to hold a failed motor at 0 N. Takes effect
    /// at the next solve; the warm start is kept where it is still meaningful.
    pub fn set_bounds(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), AllocationError> {
        let n = self.motor_count;
        for (which, bounds) in [("lower", lower), ("upper", upper)] {
            if bounds.len() != n {
                return Err(AllocationError::BoundLength {
                    which,
                    expected: n,
                    found: bounds.len(),
                });
            }
        }
        for motor in 0..n {
            let (lo, hi) = (lower[motor], upper[motor]);
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(AllocationError::InvalidBounds {
                    motor,
                    lower: lo,
                    upper: hi,
                });
            }
        }
        self.lower[..n].copy_from_slice(lower);
        self.upper[..n].copy_from_slice(upper);
        Ok(())
    }

    /// Sets the most active-set iterations one solve may take (at least 1). The default is
    /// 8 N + 16, far above what the method needs in practice (about N).
    pub fn set_max_iterations(&mut self, max_iterations: u32) {
        self.max_iterations = max_iterations.max(1);
    }

    /// Forgets the previous active set, so the next solve starts cold.
    pub fn reset_warm_start(&mut self) {
        self.warm_state = [BoundState::Free; M];
        self.cold_start_sufficed = true;
    }

    /// Solves the allocation for the desired body wrench `wrench` (N, N m, body FLU).
    ///
    /// Never allocates and never panics; the thrusts are always within the bounds and finite.
    pub fn solve(&mut self, wrench: &Vector6<f64>) -> Allocation {
        if wrench.iter().any(|v| !v.is_finite()) {
            let mut x = [0.0; M];
            let mut state = [BoundState::Free; M];
            for i in 0..self.motor_count {
                x[i] = 0.0_f64.clamp(self.lower[i], self.upper[i]);
                state[i] = self.bound_state_of(i, x[i]);
            }
            let achieved = self.wrench_of(&x);
            return Allocation {
                motor_count: self.motor_count,
                thrust_n: x,
                bound_state: state,
                achieved,
                // The desired wrench is unusable: report what the thrusts do.
                residual: -achieved,
                iterations: 0,
                status: AllocationStatus::InvalidInput,
                start: StartPoint::Cold,
            };
        }

        let mut work = Work {
            x: [0.0; M],
            state: [BoundState::Free; M],
            x_unconstrained: [0.0; M],
            g: [0.0; M],
            x_sub: [0.0; M],
            multiplier: [0.0; M],
            cold_state: [BoundState::Free; M],
        };
        let n = self.motor_count;
        work.x_unconstrained = self.unconstrained(wrench);
        let (status, iterations, start) = if self.inside_box(&work.x_unconstrained) {
            work.x = work.x_unconstrained;
            (AllocationStatus::Optimal, 1, StartPoint::Unconstrained)
        } else {
            // The linear term is only needed off the fast path.
            work.g = self.linear_term(wrench);
            let (status, iterations, start, cold_state) = self.solve_active_set(&mut work);
            self.cold_start_sufficed = cold_state == work.state;
            (status, iterations, start)
        };
        self.warm_state = work.state;

        let achieved = self.wrench_of(&work.x);
        let mut bound_state = work.state;
        for (i, state) in bound_state[..n].iter_mut().enumerate() {
            if self.is_fixed(i) {
                *state = BoundState::Fixed;
            }
        }
        Allocation {
            motor_count: n,
            thrust_n: work.x,
            bound_state,
            achieved,
            residual: wrench - achieved,
            iterations,
            status,
            start,
        }
    }

    /// The wrench that the saturated motors' bounds cost in `allocation` (the solution for
    /// `wrench`): `A (x_free - x)`, with `x_free` the optimum when only fixed motors are held
    /// (N, N m, body FLU). Zero when no motor is saturated. Unlike the residual it holds none
    /// of the regularisation's bias, so its sign tells which way each axis is saturated (the
    /// controller's anti-windup). Computed on request, so solves that do not need it pay
    /// nothing; does not allocate.
    pub fn saturation_loss(&self, wrench: &Vector6<f64>, allocation: &Allocation) -> Vector6<f64> {
        if !allocation.any_saturated() {
            return Vector6::zeros();
        }
        let n = self.motor_count;
        let mut work = Work {
            x: [0.0; M],
            state: [BoundState::Free; M],
            x_unconstrained: self.unconstrained(wrench),
            g: [0.0; M],
            x_sub: [0.0; M],
            multiplier: [0.0; M],
            cold_state: [BoundState::Free; M],
        };
        let mut fixed_only = [BoundState::Free; M];
        for (i, state) in fixed_only[..n].iter_mut().enumerate() {
            if self.is_fixed(i) {
                *state = BoundState::Lower;
            }
        }
        let free_optimum = if fixed_only == [BoundState::Free; M] {
            work.x_unconstrained
        } else if self.solve_subproblem(&fixed_only, &mut work) {
            work.x_sub
        } else {
            return Vector6::zeros();
        };
        self.wrench_of(&free_optimum) - allocation.achieved
    }

    /// The objective `1/2 x'Hx + g'x` at thrusts `thrust` for the wrench `wrench`.
    pub fn objective(&self, wrench: &Vector6<f64>, thrust: &[f64]) -> f64 {
        let g = self.linear_term(wrench);
        let mut value = 0.0;
        for i in 0..self.motor_count {
            let hx: f64 = (0..self.motor_count)
                .map(|j| self.hessian[i][j] * thrust[j])
                .sum();
            value += thrust[i] * (0.5 * hx + g[i]);
        }
        value
    }

    /// Largest violation of the KKT conditions at `thrust` for `wrench`, relative to the size of
    /// the gradient's terms: bound violations, and gradient components that a free motor or a
    /// motor on a bound should not have. 0 at the exact optimum; round-off gives about 1e-15.
    pub fn kkt_violation(&self, wrench: &Vector6<f64>, thrust: &[f64]) -> f64 {
        let g = self.linear_term(wrench);
        let n = self.motor_count;
        let x_norm = thrust[..n].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let g_norm = g[..n].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let scale = (g_norm + self.hessian_norm * x_norm).max(f64::MIN_POSITIVE);
        let mut violation = 0.0_f64;
        for i in 0..n {
            let gradient: f64 = g[i] + (0..n).map(|j| self.hessian[i][j] * thrust[j]).sum::<f64>();
            let width = (self.upper[i] - self.lower[i]).abs().max(1.0);
            let outside = (self.lower[i] - thrust[i]).max(thrust[i] - self.upper[i]);
            violation = violation.max(outside.max(0.0) / width);
            let at_lower = thrust[i] <= self.lower[i];
            let at_upper = thrust[i] >= self.upper[i];
            let wrong = match (at_lower, at_upper) {
                (true, true) => 0.0,
                (true, false) => (-gradient).max(0.0),
                (false, true) => gradient.max(0.0),
                (false, false) => gradient.abs(),
            };
            violation = violation.max(wrong / scale);
        }
        violation
    }

    /// The wrench `A x` (N, N m, body FLU) of the thrusts `thrust`.
    pub fn wrench_of(&self, thrust: &[f64]) -> Vector6<f64> {
        let n = self.motor_count;
        Vector6::from_fn(|axis, _| dot(&self.coefficients[axis][..n], &thrust[..n]))
    }

    /// The minimiser of the objective without bounds, `(A'WA + lambda I)^-1 A'W s` (N).
    pub fn unconstrained(&self, wrench: &Vector6<f64>) -> [f64; M] {
        let mut x = [0.0; M];
        for (i, row) in self.unconstrained_gain[..self.motor_count]
            .iter()
            .enumerate()
        {
            x[i] = (0..6).map(|k| row[k] * wrench[k]).sum();
        }
        x
    }

    fn linear_term(&self, wrench: &Vector6<f64>) -> [f64; M] {
        let mut g = [0.0; M];
        for (i, row) in self.a_t_w[..self.motor_count].iter().enumerate() {
            g[i] = -(0..6).map(|k| row[k] * wrench[k]).sum::<f64>();
        }
        g
    }

    fn inside_box(&self, x: &[f64; M]) -> bool {
        (0..self.motor_count).all(|i| x[i] >= self.lower[i] && x[i] <= self.upper[i])
    }

    fn is_fixed(&self, motor: usize) -> bool {
        self.lower[motor] == self.upper[motor]
    }

    fn bound_state_of(&self, motor: usize, value: f64) -> BoundState {
        if value <= self.lower[motor] {
            BoundState::Lower
        } else if value >= self.upper[motor] {
            BoundState::Upper
        } else {
            BoundState::Free
        }
    }

    fn bound_value(&self, motor: usize, state: BoundState) -> f64 {
        match state {
            BoundState::Lower => self.lower[motor],
            BoundState::Upper => self.upper[motor],
            BoundState::Free | BoundState::Fixed => f64::NAN,
        }
    }

    /// Moves `point` into the box and puts every motor that had to move (or is fixed) into the
    /// active set, keeping the motors already there.
    fn clamp_into(&self, point: &[f64; M], x: &mut [f64; M], state: &mut [BoundState; M]) {
        for i in 0..self.motor_count {
            if state[i] != BoundState::Free {
                x[i] = self.bound_value(i, state[i]);
                continue;
            }
            if self.is_fixed(i) || point[i] <= self.lower[i] {
                state[i] = BoundState::Lower;
                x[i] = self.lower[i];
            } else if point[i] >= self.upper[i] {
                state[i] = BoundState::Upper;
                x[i] = self.upper[i];
            } else {
                x[i] = point[i];
            }
        }
    }

    /// Picks the start point, then iterates the primal active-set method to the optimum.
    /// Also returns the cold start's active set.
    fn solve_active_set(
        &self,
        work: &mut Work,
    ) -> (AllocationStatus, u32, StartPoint, [BoundState; M]) {
        let (status, iterations, start) = self.iterate_from_best_start(work);
        (status, iterations, start, work.cold_state)
    }

    fn iterate_from_best_start(&self, work: &mut Work) -> (AllocationStatus, u32, StartPoint) {
        let n = self.motor_count;
        let mut iterations = 1;

        // Cold start: the unconstrained minimiser clamped into the box.
        work.state = [BoundState::Free; M];
        self.clamp_into(&work.x_unconstrained, &mut work.x, &mut work.state);
        work.cold_state = work.state;
        let mut start = StartPoint::Cold;
        // Whether work.x_sub and work.multiplier belong to work.state.
        let mut subproblem_current = false;

        // Warm start: the previous active set, if it differs from the cold one; kept when its
        // (clamped) minimiser has the lower objective.
        let mut warm_state = self.warm_state;
        for (i, state) in warm_state[..n].iter_mut().enumerate() {
            if self.is_fixed(i) {
                *state = BoundState::Lower;
            }
        }
        let worth_trying = !self.cold_start_sufficed
            && warm_state[..n].iter().any(|s| *s != BoundState::Free)
            && warm_state != work.state;
        if worth_trying {
            iterations += 1;
            if !self.solve_subproblem(&warm_state, work) {
                return (AllocationStatus::NumericalError, iterations, start);
            }
            let subproblem_state = warm_state;
            let mut warm_x = [0.0; M];
            self.clamp_into(&work.x_sub, &mut warm_x, &mut warm_state);
            if self.objective_with(&work.g, &warm_x) < self.objective_with(&work.g, &work.x) {
                work.x = warm_x;
                work.state = warm_state;
                start = StartPoint::Warm;
                subproblem_current = warm_state == subproblem_state;
            }
        }

        loop {
            if !subproblem_current {
                if iterations >= self.max_iterations {
                    return (AllocationStatus::MaxIterations, iterations, start);
                }
                iterations += 1;
                let state = work.state;
                if !self.solve_subproblem(&state, work) {
                    return (AllocationStatus::NumericalError, iterations, start);
                }
            }
            if let Some((motor, bound)) = self.step_toward_subproblem(work) {
                work.state[motor] = bound;
                work.x[motor] = self.bound_value(motor, bound);
                subproblem_current = false;
                continue;
            }
            // At the subproblem's minimiser: release the bound whose multiplier has the most
            // wrong sign, or stop if none has.
            match self.bound_to_release(work) {
                Some(motor) => {
                    work.state[motor] = BoundState::Free;
                    subproblem_current = false;
                }
                None => return (AllocationStatus::Optimal, iterations, start),
            }
        }
    }

    /// Moves the free motors from `work.x` toward the subproblem's minimiser as far as the box
    /// allows; returns the motor and bound that stopped the step, if one did.
    fn step_toward_subproblem(&self, work: &mut Work) -> Option<(usize, BoundState)> {
        let n = self.motor_count;
        let mut step = 1.0;
        let mut blocking = None;
        for i in 0..n {
            if work.state[i] != BoundState::Free {
                continue;
            }
            let (x, target) = (work.x[i], work.x_sub[i]);
            let bound = if target < self.lower[i] {
                BoundState::Lower
            } else if target > self.upper[i] {
                BoundState::Upper
            } else {
                continue;
            };
            let t = ((self.bound_value(i, bound) - x) / (target - x)).max(0.0);
            if t < step {
                step = t;
                blocking = Some((i, bound));
            }
        }
        for i in 0..n {
            if work.state[i] == BoundState::Free {
                let moved = if blocking.is_none() {
                    work.x_sub[i]
                } else {
                    work.x[i] + step * (work.x_sub[i] - work.x[i])
                };
                // Round-off must not leave the box.
                work.x[i] = moved.clamp(self.lower[i], self.upper[i]);
            }
        }
        blocking
    }

    /// The held motor whose multiplier most clearly says the objective falls if it leaves its
    /// bound, if any.
    fn bound_to_release(&self, work: &Work) -> Option<usize> {
        let mut worst = MULTIPLIER_TOLERANCE * self.gradient_scale(work);
        let mut release = None;
        for i in 0..self.motor_count {
            if self.is_fixed(i) {
                continue;
            }
            let wrong = match work.state[i] {
                BoundState::Free | BoundState::Fixed => continue,
                BoundState::Lower => -work.multiplier[i],
                BoundState::Upper => work.multiplier[i],
            };
            if wrong > worst {
                worst = wrong;
                release = Some(i);
            }
        }
        release
    }

    fn gradient_scale(&self, work: &Work) -> f64 {
        let n = self.motor_count;
        let x_norm = work.x[..n].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let g_norm = work.g[..n].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        (g_norm + self.hessian_norm * x_norm).max(f64::MIN_POSITIVE)
    }

    fn objective_with(&self, g: &[f64; M], x: &[f64; M]) -> f64 {
        let n = self.motor_count;
        let x = &x[..n];
        self.hessian[..n]
            .iter()
            .zip(x)
            .zip(&g[..n])
            .map(|((row, xi), gi)| xi * (0.5 * dot(&row[..n], x) + gi))
            .sum()
    }

    /// Minimises the objective with the motors in `state` held on their bounds: fills
    /// `work.x_sub` and `work.multiplier`. False if the Schur complement is not positive
    /// definite in floating point.
    fn solve_subproblem(&self, state: &[BoundState; M], work: &mut Work) -> bool {
        let n = self.motor_count;
        let mut active = [0usize; M];
        let mut k = 0;
        for (i, s) in state[..n].iter().enumerate() {
            if *s != BoundState::Free {
                active[k] = i;
                k += 1;
            }
        }
        work.multiplier = [0.0; M];
        // Schur complement S = H^-1[B, B] and right-hand side b - x_u[B].
        let mut schur = [[0.0; M]; M];
        let mut mu = [0.0; M];
        for r in 0..k {
            let i = active[r];
            for c in 0..=r {
                schur[r][c] = self.hessian_inverse[i][active[c]];
            }
            mu[r] = self.bound_value(i, state[i]) - work.x_unconstrained[i];
        }
        if !cholesky_solve_in_place(&mut schur, &mut mu, k) {
            return false;
        }
        // x = x_u + H^-1[:, B] mu, by rows of the symmetric H^-1 (contiguous, vectorised).
        work.x_sub = work.x_unconstrained;
        for (&motor, &m) in active[..k].iter().zip(&mu[..k]) {
            let column = &self.hessian_inverse[motor][..n];
            for (x, h) in work.x_sub[..n].iter_mut().zip(column) {
                *x += h * m;
            }
        }
        for r in 0..k {
            let i = active[r];
            work.x_sub[i] = self.bound_value(i, state[i]);
            work.multiplier[i] = mu[r];
        }
        true
    }
}

/// Solves `S y = b` for the symmetric positive definite `k x k` matrix in the lower triangle of
/// `s` (overwritten by its Cholesky factor); `b` is overwritten by `y`. False if a pivot is not
/// positive.
/// The dot product of two equally long slices.
fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

fn cholesky_solve_in_place(s: &mut [[f64; M]; M], b: &mut [f64; M], k: usize) -> bool {
    for j in 0..k {
        let pivot = s[j][j] - dot(&s[j][..j], &s[j][..j]);
        // Also false for NaN.
        if pivot.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let diagonal = pivot.sqrt();
        s[j][j] = diagonal;
        for i in j + 1..k {
            let value = s[i][j] - dot(&s[i][..j], &s[j][..j]);
            s[i][j] = value / diagonal;
        }
    }
    for i in 0..k {
        b[i] = (b[i] - dot(&s[i][..i], &b[..i])) / s[i][i];
    }
    for i in (0..k).rev() {
        let value = b[i] - (i + 1..k).map(|p| s[p][i] * b[p]).sum::<f64>();
        b[i] = value / s[i][i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two motors, one pushing along +x and one along +y, W = I, lambda = 0.1. Unconstrained,
    /// each thrust is s_i / (1 + lambda); motor 0 capped at 1 N holds there and motor 1 is
    /// unaffected (the columns are orthogonal).
    fn two_orthogonal_motors(upper: f64) -> Allocator {
        let a = Matrix6xX::from_columns(&[
            Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            Vector6::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0),
        ]);
        Allocator::new(
            &a,
            &Matrix6::identity(),
            0.1,
            &[-1.0, -1.0],
            &[upper, upper],
        )
        .expect("valid")
    }

    #[test]
    fn hand_solved_unconstrained_and_saturated() {
        let mut allocator = two_orthogonal_motors(1.0);
        let small = allocator.solve(&Vector6::new(0.55, -0.22, 3.0, 0.0, 0.0, 0.0));
        assert_eq!(small.start, StartPoint::Unconstrained);
        assert!((small.thrust()[0] - 0.5).abs() < 1e-15);
        assert!((small.thrust()[1] + 0.2).abs() < 1e-15);
        assert!(
            (small.residual[2] - 3.0).abs() < 1e-15,
            "Fz cannot be produced"
        );

        let large = allocator.solve(&Vector6::new(5.0, 0.55, 0.0, 0.0, 0.0, 0.0));
        assert_eq!(large.status, AllocationStatus::Optimal);
        assert_eq!(large.thrust()[0], 1.0);
        assert!((large.thrust()[1] - 0.5).abs() < 1e-15);
        assert_eq!(large.saturated().collect::<Vec<_>>(), vec![0]);
        assert_eq!(large.bound_state()[0], BoundState::Upper);
        assert!((large.residual[0] - 4.0).abs() < 1e-15);
    }

    #[test]
    fn equal_bounds_hold_a_motor_fixed() {
        let mut allocator = two_orthogonal_motors(1.0);
        allocator
            .set_bounds(&[0.0, -1.0], &[0.0, 1.0])
            .expect("valid");
        let result = allocator.solve(&Vector6::new(0.5, 0.55, 0.0, 0.0, 0.0, 0.0));
        assert_eq!(result.thrust()[0], 0.0);
        assert!((result.thrust()[1] - 0.5).abs() < 1e-15);
        assert_eq!(result.status, AllocationStatus::Optimal);
    }

    #[test]
    fn non_finite_wrench_gives_zero_clamped_into_box() {
        let mut allocator = two_orthogonal_motors(1.0);
        allocator
            .set_bounds(&[0.25, -1.0], &[0.75, 1.0])
            .expect("valid");
        let result = allocator.solve(&Vector6::new(f64::NAN, 0.0, 0.0, 0.0, 0.0, f64::INFINITY));
        assert_eq!(result.status, AllocationStatus::InvalidInput);
        assert_eq!(result.thrust(), &[0.25, 0.0]);
        assert!(result.residual.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn iteration_limit_still_returns_a_feasible_answer() {
        let mut allocator = two_orthogonal_motors(1.0);
        allocator.set_max_iterations(1);
        let result = allocator.solve(&Vector6::new(5.0, -7.0, 0.0, 0.0, 0.0, 0.0));
        assert!(result.iterations <= 1);
        assert!(result.thrust().iter().all(|x| (-1.0..=1.0).contains(x)));
    }

    #[test]
    fn rejects_bad_problem_data() {
        let a = Matrix6xX::from_columns(&[Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)]);
        let w = Matrix6::identity();
        assert!(matches!(
            Allocator::new(&a, &w, 0.1, &[1.0], &[0.0]),
            Err(AllocationError::InvalidBounds { motor: 0, .. })
        ));
        assert!(matches!(
            Allocator::new(&a, &w, 0.1, &[0.0, 0.0], &[1.0]),
            Err(AllocationError::BoundLength { which: "lower", .. })
        ));
        let two_parallel = Matrix6xX::from_columns(&[a.column(0), a.column(0)]);
        assert!(matches!(
            Allocator::new(&two_parallel, &w, 0.0, &[0.0; 2], &[1.0; 2]),
            Err(AllocationError::NotPositiveDefinite { .. })
        ));
        let empty = Matrix6xX::<f64>::zeros(0);
        assert!(matches!(
            Allocator::new(&empty, &w, 0.1, &[], &[]),
            Err(AllocationError::MotorCount { count: 0 })
        ));
    }
}
