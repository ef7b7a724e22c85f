//! Engine: torque map over speed × throttle, friction torque, dead time and first-order lag of the
//! throttle-to-torque path, spark-cut input and an idle-speed controller (thesis eqs 3.2 and 3.14;
//! the map is the part-load form of the parameter sheet).
//!
//! The thesis models "the combined dynamics of the mechanical throttle and torque buildup" as a
//! first-order transfer function followed by a transport delay (sec. 4.3.1). Here both act on the
//! throttle the cylinders see, so a steady throttle gives the map's torque at every speed at once,
//! and only a throttle change (a launch, a controller's torque reduction) is delayed and lagged.

mod kind;
pub use kind::{EngineSpec, IdleSpec};

use super::channels::ChannelId;
use super::force::{EvalCtx, ForceElement, Power};
use crate::math::{LevelTable, Table1};
use std::collections::VecDeque;

/// Below this speed, rad/s (about 1 rpm), the engine's friction torque fades in linearly from
/// zero. Coulomb friction that jumps from −T to +T at standstill makes a stalled engine chatter
/// about zero speed, which an adaptive integrator follows with millions of tiny steps (a dead
/// time of 10 s that held the throttle shut stalled the default scene's engine and took 31 M
/// steps instead of 1 114); faded in, a stalled engine rests. At and above this speed the
/// friction is exactly what it was (the fade factor is ±1).
pub const FRICTION_FADE_RAD_S: f64 = 0.1;

/// The direction factor of the friction torque at speed `w`: ±1 at and beyond
/// [`FRICTION_FADE_RAD_S`], linear in between.
#[inline]
fn friction_direction(w: f64) -> f64 {
    (w * (1.0 / FRICTION_FADE_RAD_S)).clamp(-1.0, 1.0)
}

/// Proportional idle-speed control: opens the throttle when the engine drops below idle.
#[derive(Debug, Clone, PartialEq)]
pub struct IdleControl {
    /// Target idle speed, rad/s.
    pub speed_rad_s: f64,
    /// Throttle per unit of relative speed error (throttle per (Δω/ω_idle)).
    pub gain: f64,
    /// Largest throttle the idle controller may command.
    pub max_throttle: f64,
}

/// Engine parameters and tick-rate internals. Brake torque on the crankshaft member:
/// `T_e = f(x, ω) · (T_full(ω) + T_fr(ω)) · (1 − spark_cut) − T_fr(ω)` where `x` is the effective
/// throttle: the commanded throttle delayed by `dead_time_s` and lagged by `torque_lag_s`.
#[derive(Debug, Clone)]
pub struct Engine {
    /// Part name.
    pub name: String,
    /// Crankshaft member (engine + pump inertia).
    pub member: usize,
    /// Full-load brake torque, N·m, over speed in rad/s.
    pub full_load: Table1,
    /// Friction torque, N·m, over speed in rad/s.
    pub friction: Table1,
    /// Part-load factor f(throttle, speed in rad/s), 0 at closed and 1 at full throttle.
    pub part_load: LevelTable,
    /// Throttle channel (0..1).
    pub throttle: ChannelId,
    /// Spark-cut channel: fraction of indicated torque removed at once (0..max).
    pub spark_cut: Option<ChannelId>,
    /// Throttle-reduction channel: throttle a controller takes off the driver's (0..1).
    pub throttle_reduction: Option<ChannelId>,
    /// Largest spark cut, fraction (the thesis: 30 %).
    pub spark_cut_max: f64,
    /// Transport delay from throttle to torque, s.
    pub dead_time_s: f64,
    /// First-order lag of the throttle-to-torque path, s (0: no lag state).
    pub torque_lag_s: f64,
    /// Throttle before t = 0 (the history the dead time reads at the start).
    pub initial_throttle: f64,
    /// Idle-speed controller, if any.
    pub idle: Option<IdleControl>,
    history: VecDeque<(f64, f64)>,
    delayed_throttle: f64,
    /// Whether the last tick changed `delayed_throttle`.
    delayed_changed: bool,
}

impl Engine {
    /// An engine with an empty throttle history (filled with `initial_throttle`).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: String,
        member: usize,
        full_load: Table1,
        friction: Table1,
        part_load: LevelTable,
        throttle: ChannelId,
        spark_cut: Option<ChannelId>,
        spark_cut_max: f64,
        dead_time_s: f64,
        torque_lag_s: f64,
        initial_throttle: f64,
        idle: Option<IdleControl>,
    ) -> Self {
        Engine {
            name,
            member,
            full_load,
            friction,
            part_load,
            throttle,
            spark_cut,
            throttle_reduction: None,
            spark_cut_max,
            dead_time_s,
            torque_lag_s,
            initial_throttle,
            idle,
            history: VecDeque::new(),
            delayed_throttle: initial_throttle,
            delayed_changed: true,
        }
    }

    /// Indicated torque the engine settles at for this throttle and speed, N·m.
    #[inline]
    pub fn indicated_target(&self, throttle: f64, omega: f64) -> f64 {
        let w = omega.max(0.0);
        self.part_load.eval(throttle, w) * (self.full_load.eval(w) + self.friction.eval(w))
    }

    fn spark_cut(&self, ctx: &EvalCtx) -> f64 {
        self.spark_cut
            .map_or(0.0, |c| ctx.input(c).clamp(0.0, self.spark_cut_max))
    }

    fn effective_throttle(&self, state: &[f64]) -> f64 {
        if self.torque_lag_s > 0.0 {
            state[0]
        } else {
            self.delayed_throttle
        }
    }

    fn indicated(&self, ctx: &EvalCtx, state: &[f64]) -> f64 {
        self.indicated_target(self.effective_throttle(state), ctx.omega[self.member])
    }

    /// The engine at the current state: adds its net torque (indicated, eq. 3.2, less
    /// friction) to `tau` and writes the torque lag's rate; returns the power and the net torque,
    /// N·m (the `engine_torque_Nm` output).
    #[inline]
    fn eval_torque(
        &self,
        ctx: &EvalCtx,
        state: &[f64],
        tau: &mut [f64],
        dstate: &mut [f64],
    ) -> (Power, f64) {
        let w = ctx.omega[self.member];
        if self.torque_lag_s > 0.0 {
            dstate[0] = (self.delayed_throttle - state[0]) / self.torque_lag_s;
        }
        // One friction lookup serves both the map (full load + friction) and the brake torque.
        let fr = self.friction.eval(w.abs());
        let wp = w.max(0.0);
        let f = self.part_load.eval(self.effective_throttle(state), wp);
        let fr_map = if wp == w.abs() {
            fr
        } else {
            self.friction.eval(wp)
        };
        let indicated = f * (self.full_load.eval(wp) + fr_map) * (1.0 - self.spark_cut(ctx));
        let friction = fr * friction_direction(w);
        tau[self.member] += indicated - friction;
        let power = Power {
            source_w: indicated * w,
            loss_w: friction * w,
        };
        (power, indicated - friction)
    }

    fn throttle_command(&self, ctx: &EvalCtx) -> f64 {
        let reduction = self
            .throttle_reduction
            .map_or(0.0, |c| ctx.input(c).clamp(0.0, 1.0));
        let driver = (ctx.input(self.throttle) - reduction).clamp(0.0, 1.0);
        match &self.idle {
            Some(idle) => {
                let w = ctx.omega[self.member];
                let err = (idle.speed_rad_s - w) / idle.speed_rad_s;
                driver.max((idle.gain * err).clamp(0.0, idle.max_throttle))
            }
            None => driver,
        }
    }
}

impl ForceElement for Engine {
    fn name(&self) -> &str {
        &self.name
    }

    fn members(&self) -> Vec<usize> {
        vec![self.member]
    }

    fn state_names(&self) -> Vec<String> {
        if self.torque_lag_s > 0.0 {
            vec![format!("{}_throttle_lagged", self.name)]
        } else {
            Vec::new()
        }
    }

    fn initial_state(&self, _ctx: &EvalCtx, out: &mut [f64]) {
        if let Some(x) = out.first_mut() {
            *x = self.initial_throttle;
        }
    }

    #[inline]
    fn eval(&self, ctx: &EvalCtx, state: &[f64], tau: &mut [f64], dstate: &mut [f64]) -> Power {
        self.eval_torque(ctx, state, tau, dstate).0
    }

    fn eval_observed(
        &self,
        ctx: &EvalCtx,
        state: &[f64],
        tau: &mut [f64],
        dstate: &mut [f64],
        out: &mut [f64],
    ) -> Power {
        let (power, torque) = self.eval_torque(ctx, state, tau, dstate);
        out[0] = torque;
        out[1] = self.effective_throttle(state);
        power
    }

    fn on_tick(&mut self, ctx: &EvalCtx) {
        let command = self.throttle_command(ctx);
        // Only changes are kept: the value at any time is that of the last change before it, so
        // a steady throttle costs one entry however long the dead time.
        if self
            .history
            .back()
            .is_none_or(|&(_, v)| v.to_bits() != command.to_bits())
        {
            self.history.push_back((ctx.t, command));
        }
        // The throttle the cylinders see now is the newest command at least `dead_time_s` old.
        let due = ctx.t - self.dead_time_s + 1e-12;
        while self.history.len() > 1 && self.history[1].0 <= due {
            self.history.pop_front();
        }
        let delayed = match self.history.front() {
            Some(&(t, v)) if t <= due => v,
            _ => self.initial_throttle,
        };
        self.delayed_changed = delayed.to_bits() != self.delayed_throttle.to_bits();
        self.delayed_throttle = delayed;
    }

    fn tick_changed_eval(&self) -> bool {
        self.delayed_changed
    }

    fn output_names(&self) -> Vec<String> {
        vec![
            format!("{}_torque_Nm", self.name),
            format!("{}_throttle_effective", self.name),
        ]
    }

    fn observe(&self, ctx: &EvalCtx, state: &[f64], out: &mut [f64]) {
        let w = ctx.omega[self.member];
        let indicated = self.indicated(ctx, state) * (1.0 - self.spark_cut(ctx));
        out[0] = indicated - self.friction.eval(w.abs()) * friction_direction(w);
        out[1] = self.effective_throttle(state);
    }
}
