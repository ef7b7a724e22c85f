//! The one-step method a plant integrates with, chosen by the scene: the explicit Dormand–Prince
//! 5(4) ([`Dopri5`]) or the linearly implicit ROS34PW2 ([`Rosenbrock`]) for stiff networks. Both
//! keep the same contract: error-controlled attempts, a dense output of the accepted step, and a
//! last evaluation of the right-hand side at the step's end that is the next step's first slope.

use super::dopri::{Dopri5, StepOutcome, Tolerance};
use super::rosenbrock::Rosenbrock;

/// Which method integrates the plant.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Method {
    /// Dormand–Prince 5(4): cheap steps, limited to |hλ| ≲ 3.3 on stiff modes.
    #[default]
    Explicit,
    /// ROS34PW2 (order 3, L-stable): a linear solve per stage, steps set by accuracy alone; for
    /// stiff parts such as a tyre's slip at low speed.
    Implicit,
    /// ROS34PW2 while the plant is stiff, then Dormand–Prince 5(4) from the first step that the
    /// explicit method takes stably (see [`Stepper::attempt`]); for runs that are stiff only at
    /// the start, such as a launch from standstill.
    Auto,
}

/// Where Dormand–Prince 5(4)'s stability region meets the negative real axis, |hλ|.
const EXPLICIT_STABILITY: f64 = 3.3;

/// A one-step method behind one interface (see the module doc).
#[derive(Debug, Clone)]
pub enum Stepper {
    /// Dormand–Prince 5(4).
    Explicit(Dopri5),
    /// ROS34PW2.
    Implicit(Rosenbrock),
    /// ROS34PW2 until the explicit method is stable at the step size, then Dormand–Prince.
    Auto {
        implicit: Box<Rosenbrock>,
        explicit: Box<Dopri5>,
        /// True from the switch on (it is made once).
        switched: bool,
    },
}

/// The method an [`Stepper::Auto`] uses now, by reference.
macro_rules! active {
    ($self:expr, $s:ident => $body:expr) => {
        match $self {
            Stepper::Explicit($s) => $body,
            Stepper::Implicit($s) => $body,
            Stepper::Auto {
                explicit: $s,
                switched: true,
                ..
            } => $body,
            Stepper::Auto { implicit: $s, .. } => $body,
        }
    };
}

impl Stepper {
    /// Work space for `n` states of which the first `n_controlled` are under error control.
    pub fn new(method: Method, n: usize, n_controlled: usize, tol: Tolerance) -> Self {
        match method {
            Method::Explicit => Stepper::Explicit(Dopri5::new(n, n_controlled, tol)),
            Method::Implicit => Stepper::Implicit(Rosenbrock::new(n, n_controlled, tol)),
            Method::Auto => Stepper::Auto {
                implicit: Box::new(Rosenbrock::new(n, n_controlled, tol)),
                explicit: Box::new(Dopri5::new(n, n_controlled, tol)),
                switched: false,
            },
        }
    }

    /// Forgets the slope at the next step's start (an input or the state was changed).
    pub fn invalidate(&mut self) {
        active!(self, s => s.invalidate())
    }

    /// Forgets the slope and, for the implicit method, the Jacobian (the equations changed).
    pub fn equations_changed(&mut self) {
        match self {
            Stepper::Explicit(s) => s.invalidate(),
            Stepper::Implicit(s) => {
                s.invalidate();
                s.invalidate_jacobian();
            }
            Stepper::Auto {
                implicit, explicit, ..
            } => {
                explicit.invalidate();
                implicit.invalidate();
                implicit.invalidate_jacobian();
            }
        }
    }

    /// Uses `slope` = f(t, y) as the first stage of the next step.
    pub fn set_first_slope(&mut self, slope: &[f64]) {
        active!(self, s => s.set_first_slope(slope))
    }

    /// The slope at the end of the accepted step.
    pub fn last_slope(&self) -> &[f64] {
        active!(self, s => s.last_slope())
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
        active!(self, s => s.attempt(f, t, y, h))
    }

    /// Lets a [`Stepper::Auto`] switch to the explicit method before the next step, once that is
    /// stable at `wanted_h`, the step size the error control asks for (before any clipping to a
    /// tick or breakpoint): when wanted_h·‖J‖∞ is within the explicit method's stability limit.
    /// The row-sum norm of the implicit method's Jacobian bounds every eigenvalue of the plant as
    /// it is now. The slope at the step's start carries over. The switch is made once: a plant
    /// that turns stiff again later is integrated explicitly at the steps stability allows.
    pub fn settle_method(&mut self, wanted_h: f64) {
        if let Stepper::Auto {
            implicit,
            explicit,
            switched: switched @ false,
        } = self
            && implicit
                .jacobian_norm()
                .is_some_and(|norm| wanted_h * norm <= EXPLICIT_STABILITY)
        {
            explicit.invalidate();
            if let Some(slope) = implicit.first_slope() {
                explicit.set_first_slope(slope);
            }
            *switched = true;
        }
    }

    /// True once an [`Stepper::Auto`] integrates explicitly (always for `Explicit`).
    pub fn is_explicit(&self) -> bool {
        matches!(
            self,
            Stepper::Explicit(_) | Stepper::Auto { switched: true, .. }
        )
    }

    /// The state at the end of the last attempted step.
    pub fn y_new(&self) -> &[f64] {
        active!(self, s => &s.y_new)
    }

    /// Accepts the step just attempted from `y` (its start state).
    pub fn accept(&mut self, y: &[f64]) {
        active!(self, s => s.accept(y))
    }

    /// The state at `t` inside the last accepted step.
    pub fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        active!(self, s => s.interpolate(t, out))
    }

    /// Start time and size of the last attempted step.
    pub fn last_step(&self) -> (f64, f64) {
        active!(self, s => s.last_step())
    }

    /// Jacobians formed so far (0 for the explicit method).
    pub fn jacobians(&self) -> u64 {
        match self {
            Stepper::Explicit(_) => 0,
            Stepper::Implicit(s) => s.jacobian_evals(),
            Stepper::Auto { implicit, .. } => implicit.jacobian_evals(),
        }
    }
}
