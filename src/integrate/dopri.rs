//! Dormand–Prince 5(4) with the free 4th-order dense output of Hairer, Nørsett & Wanner
//! (Solving ODEs I, sec. II.5 and II.6). The first `n_controlled` components are under error
//! control; the rest (energy quadratures) are integrated with the same stages but not controlled.

use super::step_control::{rms_error, step_factor};

/// Error tolerances: a component's error is scaled by `atol + rtol·|y|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (in the unit of each state).
    pub atol: f64,
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// What one attempted step gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// Scaled error norm; the step is accepted when it is at most 1.
    pub error: f64,
    /// Suggested size of the next step, s.
    pub next_h: f64,
}

/// Work space of the method for a state of fixed length.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    n: usize,
    n_controlled: usize,
    tol: Tolerance,
    /// Slope at the start of the next step (k1); valid while `k1_valid`.
    k1: Vec<f64>,
    /// Stages k2..k7 of the last attempted step. After [`Dopri5::accept`] the last one holds the
    /// step's first slope (its final slope moved to `k1`, first same as last).
    k: [Vec<f64>; 6],
    tmp: Vec<f64>,
    /// State at the end of the last attempted step.
    pub y_new: Vec<f64>,
    /// Dense-output coefficients of the last accepted step; the first is the step's start state,
    /// the others are formed on the first interpolation in the step (most steps need none).
    dense: [Vec<f64>; 5],
    /// True when `dense` is complete for the last accepted step.
    dense_ready: bool,
    t0: f64,
    h: f64,
    k1_valid: bool,
}

impl Dopri5 {
    /// Work space for `n` states, the first `n_controlled` under error control.
    pub fn new(n: usize, n_controlled: usize, tol: Tolerance) -> Self {
        let v = || vec![0.0; n];
        Dopri5 {
            n,
            n_controlled,
            tol,
            k1: v(),
            k: [v(), v(), v(), v(), v(), v()],
            tmp: v(),
            y_new: v(),
            dense: [v(), v(), v(), v(), v()],
            dense_ready: false,
            t0: 0.0,
            h: 0.0,
            k1_valid: false,
        }
    }

    /// Forgets the slope at the start of the next step (after an input or a mode changed).
    pub fn invalidate(&mut self) {
        self.k1_valid = false;
    }

    /// Uses `slope` as the first stage of the next step (the caller evaluated it already).
    pub fn set_first_slope(&mut self, slope: &[f64]) {
        self.k1.copy_from_slice(slope);
        self.k1_valid = true;
    }

    /// The slope at the end of the last accepted step (first-same-as-last), for reuse.
    pub fn last_slope(&self) -> &[f64] {
        &self.k1
    }

    /// Attempts one step of size `h` from `(t, y)`; the result is in `y_new`. On acceptance call
    /// [`Dopri5::accept`] before the next step. The dense output of the step accepted before is
    /// gone from here on.
    pub fn attempt<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        f: &mut F,
        t: f64,
        y: &[f64],
        h: f64,
    ) -> StepOutcome {
        let n = self.n;
        self.dense_ready = false;
        if !self.k1_valid {
            f(t, y, &mut self.k1);
            self.k1_valid = true;
        }
        let [k2, k3, k4, k5, k6, k7] = &mut self.k;
        // Slices of exactly n let the compiler drop the bounds checks of the stage loops.
        let y = &y[..n];
        let k1 = &self.k1[..n];
        let tmp = &mut self.tmp[..n];
        for i in 0..n {
            tmp[i] = y[i] + h * A21 * k1[i];
        }
        let (k2, k3, k4, k5, k6) = (
            &mut k2[..n],
            &mut k3[..n],
            &mut k4[..n],
            &mut k5[..n],
            &mut k6[..n],
        );
        f(t + C2 * h, tmp, k2);
        for i in 0..n {
            tmp[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        f(t + C3 * h, tmp, k3);
        for i in 0..n {
            tmp[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        f(t + C4 * h, tmp, k4);
        for i in 0..n {
            tmp[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        f(t + C5 * h, tmp, k5);
        for i in 0..n {
            tmp[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        f(t + h, tmp, k6);
        let y_new = &mut self.y_new[..n];
        let k7 = &mut k7[..n];
        for i in 0..n {
            y_new[i] =
                y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        f(t + h, y_new, k7);
        // Squared scaled errors first (a loop the compiler vectorises), then their sum in order.
        let nc = self.n_controlled;
        let (atol, rtol) = (self.tol.atol, self.tol.rtol);
        let squares = &mut tmp[..nc];
        for i in 0..nc {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let scale = atol + rtol * y[i].abs().max(y_new[i].abs());
            squares[i] = (e / scale) * (e / scale);
        }
        let mut sum = 0.0;
        for &q in squares.iter() {
            sum += q;
        }
        let error = rms_error(sum, self.n_controlled);
        // The embedded estimate is of order 4: exponent −1/5.
        let factor = step_factor(error, -0.2, false);
        self.t0 = t;
        self.h = h;
        StepOutcome {
            error,
            next_h: h * factor,
        }
    }

    /// Accepts the step just attempted from `y` (its start state): keeps what its dense output
    /// needs and makes its final slope the first slope of the next step.
    pub fn accept(&mut self, y: &[f64]) {
        self.dense[0].copy_from_slice(&y[..self.n]);
        // k7 becomes the next k1; the step's own k1 waits in k7's place for the dense output.
        std::mem::swap(&mut self.k1, &mut self.k[5]);
        self.k1_valid = true;
        self.dense_ready = false;
    }

    /// Forms the dense-output coefficients of the last accepted step (once per step).
    fn prepare_dense(&mut self) {
        if self.dense_ready {
            return;
        }
        let h = self.h;
        let n = self.n;
        let [_, k3, k4, k5, k6, k1] = &self.k;
        let (k1, k3, k4, k5, k6, k7) = (
            &k1[..n],
            &k3[..n],
            &k4[..n],
            &k5[..n],
            &k6[..n],
            &self.k1[..n],
        );
        let y_new = &self.y_new[..n];
        let [r1, r2, r3, r4, r5] = &mut self.dense;
        let (y, r2, r3, r4, r5) = (
            &r1[..n],
            &mut r2[..n],
            &mut r3[..n],
            &mut r4[..n],
            &mut r5[..n],
        );
        for i in 0..n {
            let dy = y_new[i] - y[i];
            let bspl = h * k1[i] - dy;
            r2[i] = dy;
            r3[i] = bspl;
            r4[i] = dy - h * k7[i] - bspl;
            r5[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
        self.dense_ready = true;
    }

    /// The state at time `t` inside the last accepted step (4th-order dense output); valid until
    /// the next attempt.
    pub fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        self.prepare_dense();
        let theta = if self.h > 0.0 {
            (t - self.t0) / self.h
        } else {
            0.0
        };
        let theta1 = 1.0 - theta;
        let [r1, r2, r3, r4, r5] = &self.dense;
        for i in 0..self.n {
            out[i] = r1[i] + theta * (r2[i] + theta1 * (r3[i] + theta * (r4[i] + theta1 * r5[i])));
        }
    }

    /// Start time and size of the last attempted step.
    pub fn last_step(&self) -> (f64, f64) {
        (self.t0, self.h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integrate(rtol: f64) -> (f64, usize) {
        // y' = −y + sin t, y(0) = 1 has y = 1.5 e^{−t} + (sin t − cos t)/2.
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| dy[0] = -y[0] + t.sin();
        let mut s = Dopri5::new(1, 1, Tolerance { rtol, atol: rtol });
        let (mut t, mut y, mut h, mut steps): (f64, Vec<f64>, f64, usize) =
            (0.0, vec![1.0], 1e-3, 0);
        while t < 5.0 {
            let h_try = h.min(5.0 - t);
            let out = s.attempt(&mut f, t, &y, h_try);
            if out.error <= 1.0 {
                s.accept(&y);
                t += h_try;
                y.copy_from_slice(&s.y_new);
                steps += 1;
            }
            h = out.next_h;
        }
        let exact = 1.5 * (-5.0f64).exp() + (5.0f64.sin() - 5.0f64.cos()) / 2.0;
        ((y[0] - exact).abs(), steps)
    }

    #[test]
    fn error_shrinks_with_tolerance() {
        let (e6, n6) = integrate(1e-6);
        let (e10, n10) = integrate(1e-10);
        assert!(e6 < 1e-5, "{e6}");
        assert!(e10 < 1e-9, "{e10}");
        assert!(n10 > n6);
    }

    #[test]
    fn dense_output_is_fourth_order_accurate() {
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = y[0];
        let mut s = Dopri5::new(
            1,
            1,
            Tolerance {
                rtol: 1e-6,
                atol: 1e-6,
            },
        );
        let y = vec![1.0];
        let out = s.attempt(&mut f, 0.0, &y, 0.1);
        assert!(out.error <= 1.0);
        s.accept(&y);
        let mut mid = [0.0];
        s.interpolate(0.05, &mut mid);
        assert!((mid[0] - 0.05f64.exp()).abs() < 1e-8, "{}", mid[0]);
    }
}
