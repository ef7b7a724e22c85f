//! Signal filters of the closed-loop simulations (thesis ch. 4.3).
//!
//! * [`MovingAverage`]: the "sliding average filter using the five last samples of the
//!   torque signal" (ch. 4.3.2) that makes the start value of each reference ramp robust
//!   against the band-limited measurement noise.
//! * [`FirstOrderLag`]: the clutch-actuator model `P_actual = P_command/(τ·s + 1)`
//!   (eq. 4.5), with `τ = 0` (no actuator dynamics) or `τ = 0.45 s` (eq. 4.6).

use std::collections::VecDeque;

/// Arithmetic mean of the last `n` samples pushed (a length-`n` FIR with equal weights).
///
/// Before `n` samples have been pushed it averages the samples it has, so the first
/// output equals the first sample instead of being biased towards zero.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingAverage {
    window: VecDeque<f64>,
    capacity: usize,
}

impl MovingAverage {
    /// Window length used by the thesis for the torque signal (ch. 4.3.2).
    pub const THESIS_WINDOW: usize = 5;

    /// An empty filter averaging over the last `n` samples.
    ///
    /// # Panics
    /// If `n == 0`.
    pub fn new(n: usize) -> Self {
        assert!(n > 0, "moving-average window must hold at least one sample");
        Self {
            window: VecDeque::with_capacity(n),
            capacity: n,
        }
    }

    /// Adds a sample (dropping the oldest once the window is full) and returns the new
    /// average, in the unit of the samples.
    pub fn push(&mut self, x: f64) -> f64 {
        if self.window.len() == self.capacity {
            self.window.pop_front();
        }
        self.window.push_back(x);
        self.mean_of_window()
    }

    /// The current average, or `None` before the first sample.
    pub fn value(&self) -> Option<f64> {
        (!self.window.is_empty()).then(|| self.mean_of_window())
    }

    // Summed afresh each time instead of keeping a running sum: the window is short and
    // a running add/subtract sum accumulates rounding error over a long simulation.
    fn mean_of_window(&self) -> f64 {
        self.window.iter().sum::<f64>() / self.window.len() as f64
    }

    /// Number of samples currently averaged (≤ [`MovingAverage::window_len`]).
    pub fn len(&self) -> usize {
        self.window.len()
    }

    /// True before the first sample.
    pub fn is_empty(&self) -> bool {
        self.window.is_empty()
    }

    /// True once the window holds `n` samples (warm-up finished).
    pub fn is_full(&self) -> bool {
        self.window.len() == self.capacity
    }

    /// The window length `n`.
    pub fn window_len(&self) -> usize {
        self.capacity
    }

    /// Forgets all samples.
    pub fn clear(&mut self) {
        self.window.clear();
    }
}

/// First-order lag `τ·y' = u − y` (eq. 4.5), discretised exactly for an input held
/// constant over each step (zero-order hold):
///
/// ```text
/// y(t + dt) = u + (y(t) − u)·exp(−dt/τ)
/// ```
///
/// The result is exact for any step length, so the actuator model does not depend on the
/// integrator's step size. `τ = 0` is the thesis's "no actuator dynamics" case and
/// passes the input straight through.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrderLag {
    tau_s: f64,
    y: f64,
}

impl FirstOrderLag {
    /// Actuator time constant of the thesis's "actuator dynamics considered" case
    /// (eq. 4.6), in seconds.
    pub const THESIS_ACTUATOR_TAU_S: f64 = 0.45;

    /// A lag with time constant `tau_s` \[s\] whose output starts at `initial`.
    ///
    /// # Panics
    /// If `tau_s` is negative or not finite.
    pub fn new(tau_s: f64, initial: f64) -> Self {
        assert!(
            tau_s.is_finite() && tau_s >= 0.0,
            "first-order lag time constant must be finite and >= 0, got {tau_s}"
        );
        Self { tau_s, y: initial }
    }

    /// Advances by `dt` seconds with input `u` held over the step and returns the output
    /// at the end of the step (same unit as `u`).
    ///
    /// # Panics
    /// In debug builds, if `dt` is negative.
    pub fn step(&mut self, u: f64, dt: f64) -> f64 {
        debug_assert!(dt >= 0.0, "first-order lag step must not go back in time");
        if self.tau_s == 0.0 {
            self.y = u;
        } else {
            // 1 − exp(−dt/τ) via expm1: keeps full precision when dt ≪ τ, where
            // 1 − exp(·) would cancel catastrophically.
            let gain = -(-dt / self.tau_s).exp_m1();
            self.y += (u - self.y) * gain;
        }
        self.y
    }

    /// The current output.
    pub fn value(&self) -> f64 {
        self.y
    }

    /// Sets the output (state) to `y`.
    pub fn reset(&mut self, y: f64) {
        self.y = y;
    }

    /// The time constant τ \[s\].
    pub fn tau_s(&self) -> f64 {
        self.tau_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_warm_up_and_window() {
        let mut f = MovingAverage::new(MovingAverage::THESIS_WINDOW);
        assert_eq!(f.value(), None);
        // Hand-computed: 2, (2+4)/2, (2+4+9)/3, (…+1)/4, (…+4)/5, then the window slides.
        assert_eq!(f.push(2.0), 2.0);
        assert_eq!(f.push(4.0), 3.0);
        assert_eq!(f.push(9.0), 5.0);
        assert_eq!(f.push(1.0), 4.0);
        assert!(!f.is_full());
        assert_eq!(f.push(4.0), 4.0);
        assert!(f.is_full());
        assert_eq!(f.push(12.0), 6.0); // 4+9+1+4+12 = 30
        assert_eq!(f.push(-5.0), 4.2); // 9+1+4+12−5 = 21
        assert_eq!(f.value(), Some(4.2));
        assert_eq!(f.len(), 5);
        f.clear();
        assert!(f.is_empty());
        assert_eq!(f.push(7.0), 7.0);
    }

    #[test]
    fn moving_average_of_one_is_identity() {
        let mut f = MovingAverage::new(1);
        for x in [1.0, -3.5, 8.25] {
            assert_eq!(f.push(x), x);
        }
    }

    #[test]
    fn lag_unit_step_matches_exponential() {
        let tau = 0.45;
        for dt in [1e-4, 1e-3, 0.01, 0.37] {
            let mut lag = FirstOrderLag::new(tau, 0.0);
            for k in 1..=((3.0 / dt) as usize) {
                let y = lag.step(1.0, dt);
                let t = k as f64 * dt;
                let exact = 1.0 - (-t / tau).exp();
                assert!((y - exact).abs() < 1e-12, "dt={dt} k={k}: {y} vs {exact}");
            }
        }
    }

    #[test]
    fn lag_step_size_independence() {
        let mut a = FirstOrderLag::new(0.2, 3.0);
        let mut b = FirstOrderLag::new(0.2, 3.0);
        a.step(-1.0, 0.3);
        for _ in 0..3 {
            b.step(-1.0, 0.1);
        }
        assert!((a.value() - b.value()).abs() < 1e-14);
        // Analytic: −1 + 4·exp(−1.5).
        assert!((a.value() - (-1.0 + 4.0 * (-1.5f64).exp())).abs() < 1e-14);
    }

    #[test]
    fn lag_zero_tau_passes_through() {
        let mut lag = FirstOrderLag::new(0.0, 5.0);
        assert_eq!(lag.step(2.5, 0.01), 2.5);
        assert_eq!(lag.step(-7.0, 0.0), -7.0);
        assert_eq!(lag.value(), -7.0);
    }
}
