//! The one-step method a plant integrates with, chosen by the scene: the explicit Dormand–Prince
//! 5(4) ([`Dopri5`]) or the linearly implicit ROS34PW2 ([`Rosenbrock`]) for stiff networks. Both
//! keep the same contract: error-controlled attempts, a dense output of the accepted step, and a
//! last evaluation of the right-hand side at the step's end that is the next step's first slope.

use super::dopri::{Dopri5, StepOutcome, Tolerance};
use super::rosenbrock::Rosenbrock;

/// Which method integrates the plant.
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
pub enum Method {
    /// Dormand–Prince 5(4): cheap steps, limited to |hλ| ≲ 3.3 on stiff modes.
    #[default]
    Explicit,
    /// ROS34PW2 (order 3, L-stable): a linear solve per stage, steps set by accuracy alone; for
    /// stiff parts such as a tyre's slip at low speed.
    Implicit,
}

/// A one-step method behind one interface (see the module doc).
#[derive(Debug, Clone)]
pub enum Stepper {
    /// Dormand–Prince 5(4).
    Explicit(Dopri5),
    /// ROS34PW2.
    Implicit(Rosenbrock),
}

impl Stepper {
    /// Work space for `n` states of which the first `n_controlled` are under error control.
    pub fn new(method: Method, n: usize, n_controlled: usize, tol: Tolerance) -> Self {
        match method {
            Method::Explicit => Stepper::Explicit(Dopri5::new(n, n_controlled, tol)),
            Method::Implicit => Stepper::Implicit(Rosenbrock::new(n, n_controlled, tol)),
        }
    }

    /// Forgets the slope at the next step's start (an input or the state was changed).
    pub fn invalidate(&mut self) {
        match self {
            Stepper::Explicit(s) => s.invalidate(),
            Stepper::Implicit(s) => s.invalidate(),
        }
    }

    /// Forgets the slope and, for the implicit method, the Jacobian (the equations changed).
    pub fn equations_changed(&mut self) {
        match self {
            Stepper::Explicit(s) => s.invalidate(),
            Stepper::Implicit(s) => {
                s.invalidate();
                s.invalidate_jacobian();
            }
        }
    }

    /// Uses `slope` = f(t, y) as the first stage of the next step.
    pub fn set_first_slope(&mut self, slope: &[f64]) {
        match self {
            Stepper::Explicit(s) => s.set_first_slope(slope),
            Stepper::Implicit(s) => s.set_first_slope(slope),
        }
    }

    /// The slope at the end of the accepted step.
    pub fn last_slope(&self) -> &[f64] {
        match self {
            Stepper::Explicit(s) => s.last_slope(),
            Stepper::Implicit(s) => s.last_slope(),
        }
    }

    /// Attempts a step of size `h` from `(t, y)`; the result is in [`Stepper::y_new`].
    #[inline]
    pub fn attempt<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        f: &mut F,
        t: f64,
        y: &[f64],
        h: f64,
    ) -> StepOutcome {
        match self {
            Stepper::Explicit(s) => s.attempt(f, t, y, h),
            Stepper::Implicit(s) => s.attempt(f, t, y, h),
        }
    }

    /// The state at the end of the last attempted step.
    pub fn y_new(&self) -> &[f64] {
        match self {
            Stepper::Explicit(s) => &s.y_new,
            Stepper::Implicit(s) => &s.y_new,
        }
    }

    /// Accepts the step just attempted from `y` (its start state).
    pub fn accept(&mut self, y: &[f64]) {
        match self {
            Stepper::Explicit(s) => s.accept(y),
            Stepper::Implicit(s) => s.accept(y),
        }
    }

    /// The state at `t` inside the last accepted step.
    pub fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        match self {
            Stepper::Explicit(s) => s.interpolate(t, out),
            Stepper::Implicit(s) => s.interpolate(t, out),
        }
    }

    /// Start time and size of the last attempted step.
    pub fn last_step(&self) -> (f64, f64) {
        match self {
            Stepper::Explicit(s) => s.last_step(),
            Stepper::Implicit(s) => s.last_step(),
        }
    }

    /// Jacobians formed so far (0 for the explicit method).
    pub fn jacobians(&self) -> u64 {
        match self {
            Stepper::Explicit(_) => 0,
            Stepper::Implicit(s) => s.jacobian_evals(),
        }
    }
}
