//! ROS34PW2, a linearly implicit Rosenbrock-W method for the stiff phases of the plant: four
//! stages, order 3 for *any* matrix in place of the Jacobian (W-method), an embedded solution of
//! order 2 for the error estimate, L-stable (R(∞) = 0; the embedded method is strongly A-stable
//! with R(∞) = 0.48) and stiffly accurate, with a continuous extension built from the stages.
//!
//! Source of the method: J. Rang and L. Angermann, "New Rosenbrock W-methods of order 3 for partial
//! differential algebraic equations of index 1", BIT Numerical Mathematics 45 (2005) 761–787,
//! method ROS34PW2. The coefficients α_ij, γ_ij, b_i, b̂_i below were read from PETSc,
//! `src/ts/impls/rosw/rosw.c` (scheme `TSROSWRA34PW2`, which cites that paper); the dense-output
//! weights are PETSc's `binterpt` of the same scheme. They were cross-checked against the
//! transformed tableau of OrdinaryDiffEq.jl (`ROS34PW2RodasTableau`: the `a`, `C`, `b`, `btilde`
//! obtained from these numbers by `transform` below agree to about 1e-15), and
//! the W-order conditions up to order 3 (and 2 for the embedded method) were checked numerically;
//! the tests below confirm the orders empirically.
//!
//! The method in the form of Hairer & Wanner (Solving ODEs II, sec. IV.7): with J an approximation
//! of ∂f/∂y, for i = 1..4
//!   k_i = h f(t + α_i h, y0 + Σ_{j<i} α_ij k_j) + h J Σ_{j≤i} γ_ij k_j,   y1 = y0 + Σ b_i k_i,
//! computed in the variables u_i = Σ_j γ_ij k_j, which need no product with J:
//!   (I − hγJ) u_i = hγ f(t + α_i h, y0 + Σ_{j<i} a_ij u_j) + γ Σ_{j<i} c_ij u_j,
//!   y1 = y0 + Σ m_i u_i,   with a = αΓ⁻¹, C = diag(1/γ) − Γ⁻¹, m = bᵀΓ⁻¹.
//!
//! Conventions shared with [`Dopri5`](super::Dopri5):
//! - The first `n_controlled` components are under error control and are the only ones in the
//!   linear solve; the rest (quadratures nothing depends on) get a zero Jacobian row and column, so
//!   their W block is the identity and they are integrated by the explicit Runge–Kutta method the
//!   scheme reduces to for J = 0. Being a W-method, this costs no order (3 for them too).
//! - No ∂f/∂t: the non-autonomous f is handled by the stage times t + α_i h alone. For a W-method
//!   this keeps order 3 (it is the method applied to the autonomised system with the time column
//!   of the Jacobian approximated by zero).
//! - **Last evaluation (FSAL):** `attempt` ends with a call of `f(t + h, y_new)` (the stages alone
//!   do not end there: stage 4 is at t + h but not at y_new). That slope becomes the first stage of
//!   the next step on [`Rosenbrock::accept`] and is what [`Rosenbrock::last_slope`] returns then.
//!   Per attempt: 3 stage evaluations + this one, plus `n_controlled` for a new Jacobian, plus one
//!   if the first slope was invalid. The only exception: when W = I − hγJ is singular (or not
//!   finite) the attempt returns at once with `error = ∞`, `y_new = y`, and f is not called at the
//!   step's end.
//!
//! Jacobian policy: forward differences at the step start (reusing the first slope), increments
//! √ε·max(|y_j|, atol/rtol). It is kept across steps and recomputed (a) before the first step,
//! (b) after [`Rosenbrock::invalidate_jacobian`], (c) when the previous attempt was rejected
//! (error > 1) unless the Jacobian was just computed at that same step start, (d) after
//! `max_jacobian_age` accepted steps, (e) after a singular W. A change of h alone does not
//! recompute it (J does not depend on h); it only refactors W (LU with partial pivoting,
//! n_controlled², done whenever h or J changed).
//!
//! Dense output: y(t0 + θh) = y0 + Σ_i b_i(θ) k_i with cubic b_i(θ). It has order 3 when J is the
//! exact Jacobian at the step start; with a stale J it has order 2 plus a third-order term
//! proportional to (J − ∂f/∂y), which the reuse policy keeps small.

// The coefficients are kept digit for digit as published (17 significant digits).
#![allow(clippy::excessive_precision)]

use super::dopri::{StepOutcome, Tolerance};
use super::step_control::{rms_error, step_factor};

/// W is factored again when the step differs from the one it was factored for by more than these
/// ratios (see [`Rosenbrock::attempt`]).
const REFACTOR_BELOW: f64 = 0.8;
const REFACTOR_ABOVE: f64 = 1.25;

/// Number of stages.
const S: usize = 4;
/// Degree of the dense-output polynomials.
const P: usize = 3;

/// Diagonal γ of the method.
const GAMMA: f64 = 4.358_665_215_084_590_0e-1;

/// α_ij (strictly lower triangular): the stage arguments in the k variables.
const ALPHA: [[f64; S]; S] = [
    [0.0, 0.0, 0.0, 0.0],
    [8.717_330_430_169_180_1e-1, 0.0, 0.0, 0.0],
    [
        8.445_706_001_536_942_3e-1,
        -1.129_906_423_648_418_5e-1,
        0.0,
        0.0,
    ],
    [0.0, 0.0, 1.0, 0.0],
];

/// γ_ij (lower triangular, γ on the diagonal).
const GAMMA_IJ: [[f64; S]; S] = [
    [GAMMA, 0.0, 0.0, 0.0],
    [-8.717_330_430_169_180_1e-1, GAMMA, 0.0, 0.0],
    [
        -9.033_805_701_304_408_2e-1,
        5.418_067_238_809_532_6e-2,
        GAMMA,
        0.0,
    ],
    [
        2.421_238_070_609_534_6e-1,
        -1.223_250_583_904_514_7,
        5.452_602_553_351_021_4e-1,
        GAMMA,
    ],
];

/// Weights of the third-order solution.
const B: [f64; S] = [
    2.421_238_070_609_534_6e-1,
    -1.223_250_583_904_514_7,
    1.545_260_255_335_102_0,
    4.358_665_215_084_590_0e-1,
];

/// Weights of the embedded second-order solution.
const B_HAT: [f64; S] = [
    3.781_090_314_581_936_9e-1,
    -9.604_229_221_242_317_8e-2,
    5.0e-1,
    2.179_332_607_542_295_0e-1,
];

/// Dense output: b_i(θ) = Σ_k B_DENSE[i][k] θ^(k+1).
const B_DENSE: [[f64; P]; S] = [
    [
        1.056_429_845_579_409_4,
        -1.386_488_269_975_957_3,
        0.572_182_231_457_501_6,
    ],
    [
        2.296_429_974_281_067,
        -8.262_611_700_275_677,
        4.742_931_142_090_097,
    ],
    [
        -1.307_599_564_525_376,
        7.250_979_895_056_055,
        -4.398_120_075_195_578,
    ],
    [
        -1.045_260_255_335_102,
        2.398_120_075_195_581,
        -0.916_993_298_352_019_9,
    ],
];

/// The coefficients in the u variables.
struct Scheme {
    /// a = αΓ⁻¹: stage argument y0 + Σ a_ij u_j.
    a: [[f64; S]; S],
    /// γ·C with C = diag(1/γ) − Γ⁻¹ (the diagonal is zero).
    gc: [[f64; S]; S],
    /// Stage times as fractions of h, α_i = Σ_j α_ij.
    alpha: [f64; S],
    /// m = bᵀΓ⁻¹: y1 = y0 + Σ m_j u_j.
    m: [f64; S],
    /// Error weights (b − b̂)ᵀΓ⁻¹.
    e: [f64; S],
    /// Dense output on the u: weight of u_j is Σ_k d[j][k] θ^(k+1).
    d: [[f64; P]; S],
}

/// Converts the published tableau to the u variables (evaluated at compile time).
const fn transform() -> Scheme {
    // Γ⁻¹ by forward substitution (Γ is lower triangular).
    let mut gi = [[0.0; S]; S];
    let mut i = 0;
    while i < S {
        gi[i][i] = 1.0 / GAMMA_IJ[i][i];
        let mut j = 0;
        while j < i {
            let mut sum = 0.0;
            let mut k = j;
            while k < i {
                sum += GAMMA_IJ[i][k] * gi[k][j];
                k += 1;
            }
            gi[i][j] = -sum / GAMMA_IJ[i][i];
            j += 1;
        }
        i += 1;
    }
    let mut s = Scheme {
        a: [[0.0; S]; S],
        gc: [[0.0; S]; S],
        alpha: [0.0; S],
        m: [0.0; S],
        e: [0.0; S],
        d: [[0.0; P]; S],
    };
    let mut i = 0;
    while i < S {
        let mut j = 0;
        while j < S {
            let mut a = 0.0;
            let mut k = 0;
            while k < S {
                a += ALPHA[i][k] * gi[k][j];
                k += 1;
            }
            s.a[i][j] = a;
            if j < i {
                s.gc[i][j] = -GAMMA * gi[i][j];
            }
            s.alpha[i] += ALPHA[i][j];
            s.m[i] += B[j] * gi[j][i];
            s.e[i] += (B[j] - B_HAT[j]) * gi[j][i];
            let mut p = 0;
            while p < P {
                s.d[i][p] += B_DENSE[j][p] * gi[j][i];
                p += 1;
            }
            j += 1;
        }
        i += 1;
    }
    s
}

const SCHEME: Scheme = transform();

/// Accepted steps after which the Jacobian is recomputed even if all went well.
pub const DEFAULT_MAX_JACOBIAN_AGE: u32 = 20;

/// Work space of the method for a state of fixed length.
#[derive(Debug, Clone)]
pub struct Rosenbrock {
    n: usize,
    n_controlled: usize,
    tol: Tolerance,
    /// Accepted steps after which the Jacobian is recomputed (see the module doc).
    pub max_jacobian_age: u32,
    /// Slope at the start of the next step; valid while `k1_valid`.
    k1: Vec<f64>,
    k1_valid: bool,
    /// Slope at the end of the last attempted step, f(t + h, y_new).
    f_end: Vec<f64>,
    /// Stages u_1..u_4 of the last attempted step (also the dense output of the accepted one).
    u: [Vec<f64>; S],
    /// Stage argument.
    tmp: Vec<f64>,
    /// Stage slope / Jacobian column.
    scratch: Vec<f64>,
    /// State at the end of the last attempted step.
    pub y_new: Vec<f64>,
    /// Start state of the last accepted step (for the dense output).
    y0: Vec<f64>,
    /// Finite-difference Jacobian of the controlled block, row-major n_c × n_c.
    jac: Vec<f64>,
    jac_valid: bool,
    /// Accepted steps since `jac` was formed, and the time it was formed at.
    jac_age: u32,
    jac_t: f64,
    /// LU factors of W = I − hγJ (row-major, unit lower triangle implied) and row swaps.
    lu: Vec<f64>,
    piv: Vec<usize>,
    /// Step size the factors are for; NaN when there are none.
    lu_h: f64,
    /// The last attempt had error > 1 and was not accepted.
    rejected_last: bool,
    t0: f64,
    h: f64,
    jacobian_evals: u64,
    factorizations: u64,
}

impl Rosenbrock {
    /// Work space for `n` states; the first `n_controlled` are under error control and take part
    /// in the implicit solve, the rest are quadratures (see the module doc).
    pub fn new(n: usize, n_controlled: usize, tol: Tolerance) -> Self {
        assert!(n_controlled <= n, "n_controlled > n");
        let v = || vec![0.0; n];
        let nc = n_controlled;
        Rosenbrock {
            n,
            n_controlled,
            tol,
            max_jacobian_age: DEFAULT_MAX_JACOBIAN_AGE,
            k1: v(),
            k1_valid: false,
            f_end: v(),
            u: [v(), v(), v(), v()],
            tmp: v(),
            scratch: v(),
            y_new: v(),
            y0: v(),
            jac: vec![0.0; nc * nc],
            jac_valid: false,
            jac_age: 0,
            jac_t: f64::NAN,
            lu: vec![0.0; nc * nc],
            piv: vec![0; nc],
            lu_h: f64::NAN,
            rejected_last: false,
            t0: 0.0,
            h: 0.0,
            jacobian_evals: 0,
            factorizations: 0,
        }
    }

    /// Forgets the slope at the start of the next step (after an input or a mode changed). The
    /// Jacobian is kept; call [`Rosenbrock::invalidate_jacobian`] too if it changed.
    pub fn invalidate(&mut self) {
        self.k1_valid = false;
    }

    /// Uses `slope` = f(t, y) at the start of the next step (the caller evaluated it already).
    pub fn set_first_slope(&mut self, slope: &[f64]) {
        self.k1.copy_from_slice(&slope[..self.n]);
        self.k1_valid = true;
    }

    /// After [`Rosenbrock::accept`]: f at the new state, f(t + h, y_new), evaluated as the last
    /// call of the accepted attempt (first same as last). Before any accept it is the first slope
    /// of the coming step, if one was set.
    pub fn last_slope(&self) -> &[f64] {
        &self.k1
    }

    /// Forces a new Jacobian at the next attempt.
    pub fn invalidate_jacobian(&mut self) {
        self.jac_valid = false;
    }

    /// Attempts one step of size `h` from `(t, y)`; the result is in `y_new`, and the last call of
    /// `f` is at `(t + h, y_new)` (see the module doc). On acceptance (`error <= 1`) call
    /// [`Rosenbrock::accept`] before the next step. The dense output of the step accepted before
    /// is gone from here on.
    pub fn attempt<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        f: &mut F,
        t: f64,
        y: &[f64],
        h: f64,
    ) -> StepOutcome {
        let n = self.n;
        let nc = self.n_controlled;
        let y = &y[..n];
        self.t0 = t;
        self.h = h;
        let after_rejection = self.rejected_last;
        if !self.k1_valid {
            f(t, y, &mut self.k1);
            self.k1_valid = true;
        }
        let stale_after_rejection = after_rejection && !(self.jac_age == 0 && self.jac_t == t);
        if !self.jac_valid || self.jac_age >= self.max_jacobian_age || stale_after_rejection {
            self.form_jacobian(f, t, y);
        }
        // W = I − h̃γJ factored for an h̃ near h stands for I − hγ·(h̃/h)J: for a W-method just
        // another approximation of the Jacobian, so the factors are kept while h̃/h stays near 1.
        let ratio = self.lu_h / h;
        if !(REFACTOR_BELOW..=REFACTOR_ABOVE).contains(&ratio) {
            if !self.factor(h) {
                // Singular W (or a non-finite Jacobian): a smaller step and a fresh Jacobian.
                self.lu_h = f64::NAN;
                self.jac_valid = false;
                self.y_new.copy_from_slice(y);
                self.rejected_last = true;
                return StepOutcome {
                    error: f64::INFINITY,
                    next_h: 0.2 * h,
                };
            }
            self.lu_h = h;
        }

        let hg = h * GAMMA;
        for i in 0..S {
            let (done, rest) = self.u.split_at_mut(i);
            let ui = &mut rest[0][..n];
            if i == 0 {
                for (u, &k) in ui.iter_mut().zip(&self.k1[..n]) {
                    *u = hg * k;
                }
            } else {
                let tmp = &mut self.tmp[..n];
                tmp.copy_from_slice(y);
                for (j, uj) in done.iter().enumerate() {
                    let a = SCHEME.a[i][j];
                    if a != 0.0 {
                        for (x, &du) in tmp.iter_mut().zip(&uj[..n]) {
                            *x += a * du;
                        }
                    }
                }
                f(t + SCHEME.alpha[i] * h, tmp, &mut self.scratch[..n]);
                for (u, &k) in ui.iter_mut().zip(&self.scratch[..n]) {
                    *u = hg * k;
                }
                for (j, uj) in done.iter().enumerate() {
                    let c = SCHEME.gc[i][j];
                    for (u, &du) in ui.iter_mut().zip(&uj[..n]) {
                        *u += c * du;
                    }
                }
            }
            // Controlled block: solve with W; the quadratures have W = I.
            lu_solve(&self.lu, &self.piv, &mut ui[..nc]);
        }

        let y_new = &mut self.y_new[..n];
        y_new.copy_from_slice(y);
        for (j, uj) in self.u.iter().enumerate() {
            for (x, &du) in y_new.iter_mut().zip(&uj[..n]) {
                *x += SCHEME.m[j] * du;
            }
        }
        f(t + h, y_new, &mut self.f_end[..n]);

        // Scaled RMS error over the controlled components, as Dopri5.
        let (atol, rtol) = (self.tol.atol, self.tol.rtol);
        let mut sum = 0.0;
        for i in 0..nc {
            let mut e = 0.0;
            for (j, uj) in self.u.iter().enumerate() {
                e += SCHEME.e[j] * uj[i];
            }
            let scale = atol + rtol * y[i].abs().max(y_new[i].abs());
            sum += (e / scale) * (e / scale);
        }
        let error = rms_error(sum, nc);
        // The embedded estimate is of order 2 (exponent −1/3); no growth on a rejection nor on the
        // step right after one.
        let factor = step_factor(error, -1.0 / 3.0, after_rejection);
        self.rejected_last = error > 1.0;
        StepOutcome {
            error,
            next_h: h * factor,
        }
    }

    /// Forward-difference Jacobian of the controlled block at `(t, y)`, with `k1` = f(t, y).
    fn form_jacobian<F: FnMut(f64, &[f64], &mut [f64])>(&mut self, f: &mut F, t: f64, y: &[f64]) {
        let n = self.n;
        let nc = self.n_controlled;
        let (atol, rtol) = (self.tol.atol, self.tol.rtol);
        let floor = if rtol > 0.0 && atol > 0.0 && (atol / rtol).is_finite() {
            atol / rtol
        } else {
            1.0
        };
        let sqrt_eps = f64::EPSILON.sqrt();
        let tmp = &mut self.tmp[..n];
        tmp.copy_from_slice(y);
        for j in 0..nc {
            let yj = y[j];
            tmp[j] = yj + sqrt_eps * yj.abs().max(floor);
            // The increment as represented.
            let delta = tmp[j] - yj;
            f(t, tmp, &mut self.scratch[..n]);
            tmp[j] = yj;
            for i in 0..nc {
                self.jac[i * nc + j] = (self.scratch[i] - self.k1[i]) / delta;
            }
        }
        self.jacobian_evals += 1;
        self.jac_valid = true;
        self.jac_age = 0;
        self.jac_t = t;
        self.lu_h = f64::NAN;
    }

    /// LU factors of W = I − hγJ with partial pivoting; false when W is singular or not finite.
    fn factor(&mut self, h: f64) -> bool {
        let nc = self.n_controlled;
        let hg = h * GAMMA;
        let lu = &mut self.lu;
        for (w, &jv) in lu.iter_mut().zip(&self.jac) {
            *w = -hg * jv;
        }
        for i in 0..nc {
            lu[i * nc + i] += 1.0;
        }
        self.factorizations += 1;
        for k in 0..nc {
            let mut p = k;
            let mut best = lu[k * nc + k].abs();
            for r in k + 1..nc {
                let v = lu[r * nc + k].abs();
                if v > best {
                    best = v;
                    p = r;
                }
            }
            if best == 0.0 || !best.is_finite() {
                return false;
            }
            self.piv[k] = p;
            if p != k {
                let (upper, lower) = lu.split_at_mut(p * nc);
                upper[k * nc..(k + 1) * nc].swap_with_slice(&mut lower[..nc]);
            }
            // Whole rows as slices, so that the update loops carry no index checks.
            let (upper, lower) = lu.split_at_mut((k + 1) * nc);
            let pivot_row = &upper[k * nc..];
            let pivot = pivot_row[k];
            for row in lower.chunks_exact_mut(nc) {
                let l = row[k] / pivot;
                row[k] = l;
                if l != 0.0 {
                    for (x, &u) in row[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                        *x -= l * u;
                    }
                }
            }
        }
        // A finite Jacobian can still give non-finite factors (overflow).
        lu.iter().all(|v| v.is_finite())
    }

    /// Accepts the step just attempted from `y` (its start state): keeps what its dense output
    /// needs and makes its final slope f(t + h, y_new) the first slope of the next step.
    pub fn accept(&mut self, y: &[f64]) {
        self.y0.copy_from_slice(&y[..self.n]);
        std::mem::swap(&mut self.k1, &mut self.f_end);
        self.k1_valid = true;
        self.jac_age = self.jac_age.saturating_add(1);
        self.rejected_last = false;
    }

    /// The state at time `t` inside the last accepted step (cubic dense output, see the module
    /// doc); valid until the next attempt.
    pub fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        let theta = if self.h != 0.0 {
            (t - self.t0) / self.h
        } else {
            0.0
        };
        let mut w = [0.0; S];
        for (wj, dj) in w.iter_mut().zip(&SCHEME.d) {
            *wj = theta * (dj[0] + theta * (dj[1] + theta * dj[2]));
        }
        let out = &mut out[..self.n];
        out.copy_from_slice(&self.y0);
        for (wj, uj) in w.iter().zip(&self.u) {
            for (x, &du) in out.iter_mut().zip(uj) {
                *x += wj * du;
            }
        }
    }

    /// Start time and size of the last attempted step.
    pub fn last_step(&self) -> (f64, f64) {
        (self.t0, self.h)
    }

    /// Number of Jacobians formed (each costs `n_controlled` evaluations of f).
    pub fn jacobian_evals(&self) -> u64 {
        self.jacobian_evals
    }

    /// Number of LU factorisations of W.
    pub fn factorizations(&self) -> u64 {
        self.factorizations
    }
}

/// Solves (LU) x = b in place, with the row swaps `piv` applied to b first; `lu` holds the factors
/// row by row. Each unknown is its row's contiguous multiply-subtract sweep over the unknowns
/// already found, in the order a column-by-column elimination would apply the same updates (so
/// the rounding is that of the textbook substitution).
fn lu_solve(lu: &[f64], piv: &[usize], x: &mut [f64]) {
    let nc = x.len();
    if nc == 0 {
        return;
    }
    for (k, &p) in piv.iter().enumerate().take(nc) {
        x.swap(k, p);
    }
    for (r, row) in lu.chunks_exact(nc).enumerate().skip(1) {
        let mut s = x[r];
        for (&l, &xk) in row[..r].iter().zip(&x[..r]) {
            s -= l * xk;
        }
        x[r] = s;
    }
    for (r, row) in lu.chunks_exact(nc).enumerate().rev() {
        let mut s = x[r];
        for (&u, &xk) in row[r + 1..].iter().zip(&x[r + 1..]).rev() {
            s -= u * xk;
        }
        x[r] = s / row[r];
    }
}

#[cfg(test)]
mod tests {
    use super::super::dopri::Dopri5;
    use super::*;

    fn tol(t: f64) -> Tolerance {
        Tolerance { rtol: t, atol: t }
    }

    /// Adaptive run from `y0` over `[0, t_end]`: (final state, accepted, rejected).
    fn run_adaptive<F: FnMut(f64, &[f64], &mut [f64])>(
        s: &mut Rosenbrock,
        mut f: F,
        y0: &[f64],
        t_end: f64,
        h0: f64,
    ) -> (Vec<f64>, usize, usize) {
        let (mut t, mut y, mut h) = (0.0, y0.to_vec(), h0);
        let (mut acc, mut rej) = (0, 0);
        while t < t_end {
            assert!(acc + rej < 100_000, "step budget exhausted at t = {t}");
            let h_try = h.min(t_end - t);
            let out = s.attempt(&mut f, t, &y, h_try);
            if out.error <= 1.0 {
                s.accept(&y);
                t = if h_try == t_end - t { t_end } else { t + h_try };
                y.copy_from_slice(&s.y_new);
                acc += 1;
            } else {
                rej += 1;
            }
            h = out.next_h;
        }
        (y, acc, rej)
    }

    /// Fixed steps (all accepted) over `[0, t_end]`.
    fn run_fixed<F: FnMut(f64, &[f64], &mut [f64])>(
        s: &mut Rosenbrock,
        mut f: F,
        y0: &[f64],
        t_end: f64,
        steps: usize,
    ) -> Vec<f64> {
        let h = t_end / steps as f64;
        let mut y = y0.to_vec();
        for k in 0..steps {
            s.attempt(&mut f, k as f64 * h, &y, h);
            s.accept(&y);
            y.copy_from_slice(&s.y_new);
        }
        y
    }

    /// y' = −y + sin t, y(0) = 1 has y = 1.5 e^{−t} + (sin t − cos t)/2.
    fn forced(t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -y[0] + t.sin();
    }
    fn forced_exact(t: f64) -> f64 {
        1.5 * (-t).exp() + (t.sin() - t.cos()) / 2.0
    }

    #[test]
    fn error_falls_with_tolerance_and_fixed_steps_show_order_three() {
        let mut errors = Vec::new();
        for rt in [1e-4, 1e-6, 1e-8] {
            let mut s = Rosenbrock::new(1, 1, tol(rt));
            let (y, _, _) = run_adaptive(&mut s, forced, &[1.0], 5.0, 1e-3);
            errors.push((y[0] - forced_exact(5.0)).abs());
        }
        assert!(
            errors[0] < 1e-3 && errors[1] < 1e-5 && errors[2] < 1e-7,
            "{errors:?}"
        );
        assert!(
            errors[1] < errors[0] / 10.0 && errors[2] < errors[1] / 10.0,
            "{errors:?}"
        );

        // Non-autonomous with no ∂f/∂t term: still third order.
        let e = |steps| {
            let mut s = Rosenbrock::new(1, 1, tol(1e-6));
            (run_fixed(&mut s, forced, &[1.0], 2.0, steps)[0] - forced_exact(2.0)).abs()
        };
        let (e1, e2) = (e(20), e(40));
        let order = (e1 / e2).log2();
        assert!((order - 3.0).abs() < 0.5, "order {order} ({e1}, {e2})");
    }

    #[test]
    fn stale_jacobian_keeps_order_three() {
        // The Jacobian is formed once at t = 0 and never again, so the steps run with a wrong one
        // (W-method property; a classical Rosenbrock method would drop to order 2).
        let order = |f: fn(f64, &[f64], &mut [f64]), y0: f64, exact: f64, steps: usize| {
            let e = |steps| {
                let mut s = Rosenbrock::new(1, 1, tol(1e-6));
                s.max_jacobian_age = u32::MAX;
                let y = run_fixed(&mut s, f, &[y0], 3.0, steps);
                assert_eq!(s.jacobian_evals(), 1);
                (y[0] - exact).abs()
            };
            let (e1, e2) = (e(steps), e(2 * steps));
            ((e1 / e2).log2(), e1, e2)
        };
        // y' = −y², y(0) = 1: y = 1/(1 + t); J = −2y runs from −2 to −0.5.
        let (p, e1, e2) = order(|_t, y, dy| dy[0] = -y[0] * y[0], 1.0, 0.25, 30);
        assert!((p - 3.0).abs() < 0.5, "order {p} ({e1}, {e2})");
        // Non-autonomous too: y' = −y² + (2 + cos t)² − sin t has y = 2 + cos t (the stale-J
        // term is large here, so the ratio approaches 8 from below; 2.9 at these steps).
        let f = |t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = -y[0] * y[0] + (2.0 + t.cos()).powi(2) - t.sin();
        };
        let (p, e1, e2) = order(f, 3.0, 2.0 + 3f64.cos(), 240);
        assert!((p - 3.0).abs() < 0.5, "order {p} ({e1}, {e2})");
    }

    /// y' = A y with eigenvalues −1 and −1e4 (eigenvectors (1, 1) and (1, −1)), y(0) = (1, 0):
    /// y = e^{−t}(1, 1)/2 + e^{−1e4 t}(1, −1)/2.
    fn stiff(_t: f64, y: &[f64], dy: &mut [f64]) {
        let (p, q) = ((-1.0 - 1e4) / 2.0, (-1.0 + 1e4) / 2.0);
        dy[0] = p * y[0] + q * y[1];
        dy[1] = q * y[0] + p * y[1];
    }

    #[test]
    fn stiff_system_takes_far_fewer_steps_than_dopri5() {
        let t_end = 2.0;
        let mut s = Rosenbrock::new(2, 2, tol(1e-6));
        let (y, acc, rej) = run_adaptive(&mut s, stiff, &[1.0, 0.0], t_end, 1e-6);
        let slow = 0.5 * (-t_end).exp();
        let err = (y[0] - slow).abs().max((y[1] - slow).abs());
        assert!(err < 1e-5, "error {err}");

        let mut d = Dopri5::new(2, 2, tol(1e-6));
        let (mut t, mut yd, mut h, mut dsteps) = (0.0, vec![1.0, 0.0], 1e-6f64, 0usize);
        while t < t_end {
            let h_try = h.min(t_end - t);
            let out = d.attempt(&mut stiff, t, &yd, h_try);
            if out.error <= 1.0 {
                d.accept(&yd);
                t += h_try;
                yd.copy_from_slice(&d.y_new);
                dsteps += 1;
            }
            h = out.next_h;
        }
        eprintln!(
            "stiff: Rosenbrock {acc} accepted, {rej} rejected, {} Jacobians; Dopri5 {dsteps}",
            s.jacobian_evals()
        );
        assert!(acc * 10 < dsteps, "Rosenbrock {acc} vs Dopri5 {dsteps}");
    }

    #[test]
    fn dense_output_is_third_order() {
        // y' = y from y = 1: the interpolant at mid-step against e^{h/2}.
        let mid_error = |h: f64| {
            let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = y[0];
            let mut s = Rosenbrock::new(1, 1, tol(1e-6));
            let y = [1.0];
            s.attempt(&mut f, 0.0, &y, h);
            s.accept(&y);
            let mut out = [0.0];
            s.interpolate(0.0, &mut out);
            assert_eq!(out[0], 1.0);
            s.interpolate(h, &mut out);
            assert!((out[0] - s.y_new[0]).abs() < 1e-14);
            s.interpolate(0.5 * h, &mut out);
            (out[0] - (0.5 * h).exp()).abs()
        };
        let (e1, e2) = (mid_error(0.1), mid_error(0.05));
        // Local error O(h^4) of the interpolant.
        assert!(e1 < 1e-5, "{e1}");
        let order = (e1 / e2).log2();
        assert!(
            order > 3.5 && order < 4.6,
            "local order {order} ({e1}, {e2})"
        );
    }

    fn van_der_pol(_t: f64, y: &[f64], dy: &mut [f64]) {
        let mu = 1000.0;
        dy[0] = y[1];
        dy[1] = mu * (1.0 - y[0] * y[0]) * y[1] - y[0];
    }

    #[test]
    fn van_der_pol_stiff_agrees_across_tolerances() {
        // Over [0, 1000]: the slow branch from y1 = 2 and the fast jump near t = 807.
        let t_end = 1000.0;
        let mut loose = Rosenbrock::new(2, 2, tol(1e-6));
        let (a, acc, rej) = run_adaptive(&mut loose, van_der_pol, &[2.0, 0.0], t_end, 1e-6);
        let mut tight = Rosenbrock::new(2, 2, tol(1e-9));
        let (b, acc9, _) = run_adaptive(&mut tight, van_der_pol, &[2.0, 0.0], t_end, 1e-6);
        eprintln!("vdp: 1e-6 {acc}+{rej} steps, 1e-9 {acc9}; {a:?} vs {b:?}");
        // An explicit method would need about 1e6 steps here (|λ| up to 3000).
        assert!(acc + rej < 3000, "{acc} + {rej}");
        assert!((a[0] - b[0]).abs() < 1e-4, "{a:?} vs {b:?}");
        assert!((a[1] - b[1]).abs() < 1e-3 * b[1].abs(), "{a:?} vs {b:?}");
        // Past the jump, on the negative slow branch.
        assert!(b[0] < -1.0 && b[0] > -2.0, "{b:?}");
    }

    #[test]
    fn quadrature_components_integrate() {
        // y' = −y, q' = y: q(2) = 1 − e^{−2}; q is outside the solve and the error control.
        let f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = -y[0];
            dy[1] = y[0];
        };
        let mut s = Rosenbrock::new(2, 1, tol(1e-8));
        let (y, _, _) = run_adaptive(&mut s, f, &[1.0, 0.0], 2.0, 1e-3);
        let exact = 1.0 - (-2f64).exp();
        assert!((y[1] - exact).abs() < 1e-7, "{} vs {exact}", y[1]);
        assert!((y[0] - (-2f64).exp()).abs() < 1e-7);

        // Fixed steps: the quadrature converges with order 3 too.
        let e = |steps| {
            let mut s = Rosenbrock::new(2, 1, tol(1e-6));
            (run_fixed(&mut s, f, &[1.0, 0.0], 2.0, steps)[1] - exact).abs()
        };
        let order = (e(10) / e(20)).log2();
        assert!((order - 3.0).abs() < 0.5, "order {order}");
    }

    #[test]
    fn last_call_is_at_the_step_end_and_becomes_the_first_slope() {
        let mut last = (f64::NAN, vec![0.0; 2]);
        let mut calls = 0usize;
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| {
            stiff(t, y, dy);
            last = (t, y.to_vec());
            calls += 1;
        };
        let mut s = Rosenbrock::new(2, 2, tol(1e-6));
        let y = [1.0, 0.0];
        s.attempt(&mut f, 0.5, &y, 1e-5);
        let y_new = s.y_new.clone();
        s.accept(&y);
        assert_eq!(last.0, 0.5 + 1e-5);
        assert_eq!(last.1, y_new);
        // 1 first slope + 2 Jacobian columns + 3 stages + 1 at the end.
        assert_eq!(calls, 7);
        let mut expected = [0.0; 2];
        stiff(0.5 + 1e-5, &y_new, &mut expected);
        assert_eq!(s.last_slope(), &expected);
    }

    #[test]
    fn singular_w_and_nan_give_infinite_error() {
        // f = y from y = 1: the difference quotient is exactly 1 (increment 2^-26), and h with
        // hγ = 1 exactly makes W = 1 − hγ·1 = 0.
        let mut h = 1.0 / GAMMA;
        while h * GAMMA != 1.0 {
            h = if h * GAMMA > 1.0 {
                h.next_down()
            } else {
                h.next_up()
            };
        }
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = y[0];
        let mut s = Rosenbrock::new(1, 1, tol(1e-6));
        let out = s.attempt(&mut f, 0.0, &[1.0], h);
        assert_eq!(out.error, f64::INFINITY);
        assert!(out.next_h < h);
        assert_eq!(s.y_new, [1.0]);
        // A smaller step works (and forms a new Jacobian).
        let out = s.attempt(&mut f, 0.0, &[1.0], 1e-3);
        assert!(out.error <= 1.0, "{}", out.error);
        assert_eq!(s.jacobian_evals(), 2);

        let mut g = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = if y[0] < 0.999 { f64::NAN } else { -y[0] }
        };
        let mut s = Rosenbrock::new(1, 1, tol(1e-6));
        let out = s.attempt(&mut g, 0.0, &[1.0], 0.1);
        assert_eq!(out.error, f64::INFINITY);
        assert!(out.next_h < 0.1);
    }

    #[test]
    fn jacobian_is_reused_and_refreshed_after_rejection() {
        let mut s = Rosenbrock::new(2, 2, tol(1e-6));
        let y = [1.0, 0.0];
        // A huge step on the transient is rejected with a fresh Jacobian: the retry keeps it.
        let out = s.attempt(&mut stiff, 0.0, &y, 0.5);
        assert!(out.error > 1.0);
        let out2 = s.attempt(&mut stiff, 0.0, &y, out.next_h);
        assert_eq!(s.jacobian_evals(), 1);
        assert!(
            out2.next_h <= out.next_h,
            "no growth right after a rejection"
        );
        // Many accepted steps with one Jacobian, then the age limit.
        let (_, acc, rej) = run_adaptive(&mut s, stiff, &y, 2.0, 1e-6);
        let jacs = s.jacobian_evals() as usize;
        eprintln!("reuse: {jacs} Jacobians for {acc} accepted, {rej} rejected steps");
        assert!(
            jacs <= 2 + acc / DEFAULT_MAX_JACOBIAN_AGE as usize + rej,
            "{jacs}"
        );
        s.invalidate_jacobian();
        let before = s.jacobian_evals();
        s.attempt(&mut stiff, 0.0, &y, 1e-6);
        assert_eq!(s.jacobian_evals(), before + 1);
    }
}
