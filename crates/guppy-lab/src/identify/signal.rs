//! Signal helpers of the identification: a zero-phase low-pass filter and the thrusters'
//! first-order lag applied to recorded (sample-and-hold) thrust commands.

/// A second-order Butterworth low-pass (bilinear transform) for a sample rate and cutoff.
#[derive(Clone, Copy, Debug)]
pub struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    /// The filter for `cutoff_hz` at `rate_hz` (cutoff below half the rate).
    pub fn low_pass(cutoff_hz: f64, rate_hz: f64) -> Self {
        let k = (std::f64::consts::PI * (cutoff_hz / rate_hz).min(0.49)).tan();
        let q = std::f64::consts::FRAC_1_SQRT_2;
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        Self {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
        }
    }

    /// Runs the filter over `x` in place, started at rest on the first value (no step at the
    /// start).
    fn run(&self, x: &mut [f64]) {
        let Some(&first) = x.first() else {
            return;
        };
        let (mut x1, mut x2, mut y1, mut y2) = (first, first, first, first);
        for value in x.iter_mut() {
            let x0 = *value;
            let y0 =
                self.b[0] * x0 + self.b[1] * x1 + self.b[2] * x2 - self.a[0] * y1 - self.a[1] * y2;
            (x2, x1, y2, y1) = (x1, x0, y1, y0);
            *value = y0;
        }
    }

    /// Forward then backward: zero phase, the magnitude response squared.
    pub fn zero_phase(&self, x: &mut [f64]) {
        self.run(x);
        x.reverse();
        self.run(x);
        x.reverse();
    }
}

/// Central-difference derivative of `x` sampled at `t` (s); one-sided at the ends.
pub fn derivative(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let dt = t[b] - t[a];
            if dt > 0.0 { (x[b] - x[a]) / dt } else { 0.0 }
        })
        .collect()
}

/// One motor's recorded thrust commands: each value holds from its time to the next (s, N).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HeldSeries {
    /// Times, non-decreasing (s).
    pub t_s: Vec<f64>,
    /// Values (N).
    pub value: Vec<f64>,
}

/// The output at each time of `queries` (s, non-decreasing) of a first-order lag with time
/// constant `tau_s` (>= 0; 0 follows at once) driven by `input` delayed by `delay_s`; zero
/// before the first command.
pub fn lagged(input: &HeldSeries, tau_s: f64, delay_s: f64, queries: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(queries.len());
    let (mut y, mut target, mut now) = (0.0, 0.0, f64::NEG_INFINITY);
    let mut next = 0;
    let advance = |y: f64, target: f64, dt: f64| {
        if tau_s <= 0.0 || !dt.is_finite() {
            target
        } else {
            target + (y - target) * (-dt / tau_s).exp()
        }
    };
    for &q in queries {
        while next < input.t_s.len() && input.t_s[next] + delay_s <= q {
            let at = input.t_s[next] + delay_s;
            if now.is_finite() {
                y = advance(y, target, at - now);
            }
            now = at;
            target = input.value[next];
            next += 1;
        }
        if now.is_finite() {
            y = advance(y, target, q - now);
            now = q;
        }
        out.push(y);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lag_reaches_63_percent_after_one_time_constant() {
        let input = HeldSeries {
            t_s: vec![1.0],
            value: vec![10.0],
        };
        let y = lagged(&input, 0.1, 0.02, &[0.5, 1.0, 1.02, 1.12, 5.0]);
        assert_eq!(y[0], 0.0);
        assert_eq!(y[1], 0.0);
        assert!((y[2] - 0.0).abs() < 1e-12);
        assert!(
            (y[3] - 10.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-9,
            "{y:?}"
        );
        assert!((y[4] - 10.0).abs() < 1e-9);
    }

    #[test]
    fn zero_phase_filter_keeps_a_constant_and_a_slow_sine() {
        let filter = Biquad::low_pass(2.0, 50.0);
        let mut x = vec![3.0; 200];
        filter.zero_phase(&mut x);
        assert!(x.iter().all(|v| (v - 3.0).abs() < 1e-9));
        let t: Vec<f64> = (0..1000).map(|i| f64::from(i) / 50.0).collect();
        let mut s: Vec<f64> = t.iter().map(|t| (t * 1.0).sin()).collect();
        filter.zero_phase(&mut s);
        for i in 200..800 {
            assert!((s[i] - t[i].sin()).abs() < 0.01, "{i}");
        }
    }
}
