//! The interface of a force element: a part that turns the state into generalized torques on the
//! members it touches (engine, converter, shaft, tyre, loads). Plugin crates implement it too.

use super::channels::ChannelId;

/// What a force element sees when it is evaluated.
#[derive(Debug, Clone, Copy)]
pub struct EvalCtx<'a> {
    /// Time, s.
    pub t: f64,
    /// Speeds of all members: rad/s for rotating members, m/s for a translating body.
    pub omega: &'a [f64],
    /// Values of all input channels at `t`, indexed by [`ChannelId`].
    pub inputs: &'a [f64],
}

impl EvalCtx<'_> {
    /// The value of one input channel.
    #[inline]
    pub fn input(&self, id: ChannelId) -> f64 {
        self.inputs[id.0]
    }
}

/// Power flows of one element at one instant, W. For every element
/// `Σ τ_i·ω_i + d(stored energy)/dt = source_w − loss_w`: that identity is what the energy balance
/// of a run adds up.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Power {
    /// Power brought into the system (combustion, a driving torque source).
    pub source_w: f64,
    /// Power dissipated (friction, slip, damping, drag).
    pub loss_w: f64,
}

/// A part that exerts torques (or forces) on members as a function of time, speeds, inputs and its
/// own continuous states.
pub trait ForceElement: Send + Sync + std::fmt::Debug {
    /// The part's name in the scene.
    fn name(&self) -> &str;

    /// The members it acts on (used to check that every member is connected).
    fn members(&self) -> Vec<usize>;

    /// Names of its continuous states (their count is the state length handed to `eval`).
    fn state_names(&self) -> Vec<String> {
        Vec::new()
    }

    /// Initial values of its states, given the initial speeds and inputs.
    fn initial_state(&self, _ctx: &EvalCtx, _out: &mut [f64]) {}

    /// Adds its torques to `tau`, writes its state derivatives to `dstate`, returns its power.
    fn eval(&self, ctx: &EvalCtx, state: &[f64], tau: &mut [f64], dstate: &mut [f64]) -> Power;

    /// Energy stored in its states (spring energy, potential energy), J.
    fn stored_energy(&self, _state: &[f64]) -> f64 {
        0.0
    }

    /// Called once per control tick before the plant step, with the inputs and speeds at the tick
    /// (dead-time buffers and tick-rate controllers inside a part live here).
    fn on_tick(&mut self, _ctx: &EvalCtx) {}

    /// Whether the last [`on_tick`](ForceElement::on_tick) may have changed what `eval` gives
    /// for the same time, state and inputs (a dead-time buffer that moved on). When no element
    /// reports a change and no input moved, the plant keeps the slope of the last step at the
    /// tick instead of evaluating it again. The default, `true`, is always safe; an element
    /// without tick-rate internals returns `false`.
    fn tick_changed_eval(&self) -> bool {
        true
    }

    /// Number of its guards: zero-crossing functions of time, speeds, inputs and its own states at
    /// which its law changes form (the edges of a dead band). The plant locates their crossings as
    /// it locates the friction elements' (see [`guards`](ForceElement::guards)). Fixed for a run;
    /// 0, the default, for a smooth law (and then the plant never asks for guards).
    fn guard_count(&self) -> usize {
        0
    }

    /// Writes its [`guard_count`](ForceElement::guard_count) guard values to `out`. Each is ≥ 0
    /// while the element's discrete state (the form of its law that `eval` uses now) holds and
    /// turns negative where it must change: a guard going from ≥ 0 at a step's start to < 0 at
    /// its end is an event, located on the step's dense output to the plant's event tolerance,
    /// and [`on_guard`](ForceElement::on_guard) is called there. Within a step `eval` must keep
    /// the form of its discrete state (extended smoothly beyond the guard), so that the step's
    /// dense output is smooth and the crossing is found where the exact solution has it.
    fn guards(&self, _ctx: &EvalCtx, _state: &[f64], _out: &mut [f64]) {}

    /// Sets its discrete state from the state at the start of a run (after
    /// [`initial_state`](ForceElement::initial_state)); every guard must be ≥ 0 after it.
    fn init_guards(&mut self, _ctx: &EvalCtx, _state: &[f64]) {}

    /// Called where guard `index` crossed zero (at the right end of the located bracket, where
    /// the guard is just below 0), or where it is below 0 at the state stepping starts from.
    /// Switches the element's discrete state so that its guards are ≥ 0 again, and names what
    /// happened (`contact_forward`, snake_case, a word the plant reports as the event's kind), or
    /// `None` when nothing changed.
    fn on_guard(&mut self, _index: usize, _ctx: &EvalCtx, _state: &[f64]) -> Option<&'static str> {
        None
    }

    /// Names of the quantities it reports to the trace, with units (`engine_torque_Nm`).
    fn output_names(&self) -> Vec<String> {
        Vec::new()
    }

    /// Writes the reported quantities, in the order of `output_names`.
    fn observe(&self, _ctx: &EvalCtx, _state: &[f64], _out: &mut [f64]) {}

    /// [`eval`](ForceElement::eval) and [`observe`](ForceElement::observe) at once, for the
    /// evaluation at a tick's state that the recorder reads; a part whose outputs share work with
    /// its torques (a map lookup) computes that work once. Must write what the two would.
    fn eval_observed(
        &self,
        ctx: &EvalCtx,
        state: &[f64],
        tau: &mut [f64],
        dstate: &mut [f64],
        out: &mut [f64],
    ) -> Power {
        let power = self.eval(ctx, state, tau, dstate);
        self.observe(ctx, state, out);
        power
    }
}
