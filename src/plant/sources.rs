//! Generic torque sources and loads.

mod kinds;
pub use kinds::{QuadraticLoadSpec, TorqueSourceSpec};

use super::channels::ChannelId;
use super::force::{EvalCtx, ForceElement, Power};

/// A torque driven by an input channel, acting on `member` and reacting on `reaction` (or on the
/// housing when there is none), N·m.
#[derive(Debug, Clone)]
pub struct TorqueSource {
    /// Part name.
    pub name: String,
    /// Member the torque drives.
    pub member: usize,
    /// Member that takes the reaction, if not the housing.
    pub reaction: Option<usize>,
    /// Torque channel, N·m.
    pub torque: ChannelId,
}

impl ForceElement for TorqueSource {
    fn name(&self) -> &str {
        &self.name
    }

    fn tick_changed_eval(&self) -> bool {
        false
    }

    fn members(&self) -> Vec<usize> {
        std::iter::once(self.member).chain(self.reaction).collect()
    }

    #[inline]
    fn eval(&self, ctx: &EvalCtx, _state: &[f64], tau: &mut [f64], _dstate: &mut [f64]) -> Power {
        let t = ctx.input(self.torque);
        tau[self.member] += t;
        let mut rel = ctx.omega[self.member];
        if let Some(r) = self.reaction {
            tau[r] -= t;
            rel -= ctx.omega[r];
        }
        Power {
            source_w: t * rel,
            loss_w: 0.0,
        }
    }

    fn output_names(&self) -> Vec<String> {
        vec![format!("{}_torque_Nm", self.name)]
    }

    fn observe(&self, ctx: &EvalCtx, _state: &[f64], out: &mut [f64]) {
        out[0] = ctx.input(self.torque);
    }
}

/// A speed-dependent load `T = −(c0·sat(ω/ω_0) + c1·ω + c2·ω|ω|)` on one member (a pump, a fan,
/// a dynamometer); the constant part fades in below `speed_floor_rad_s` so that it is defined at
/// standstill.
#[derive(Debug, Clone)]
pub struct QuadraticLoad {
    /// Part name.
    pub name: String,
    /// Loaded member.
    pub member: usize,
    /// Constant torque, N·m.
    pub c0: f64,
    /// Linear coefficient, N·m·s/rad.
    pub c1: f64,
    /// Quadratic coefficient, N·m·s²/rad².
    pub c2: f64,
    /// Fade-in speed of the constant part, rad/s.
    pub speed_floor_rad_s: f64,
}

impl QuadraticLoad {
    /// Load torque magnitude with sign of the speed, N·m.
    #[inline]
    pub fn torque(&self, w: f64) -> f64 {
        self.c0 * (w / self.speed_floor_rad_s).clamp(-1.0, 1.0)
            + self.c1 * w
            + self.c2 * w * w.abs()
    }
}

impl ForceElement for QuadraticLoad {
    fn name(&self) -> &str {
        &self.name
    }

    fn tick_changed_eval(&self) -> bool {
        false
    }

    fn members(&self) -> Vec<usize> {
        vec![self.member]
    }

    #[inline]
    fn eval(&self, ctx: &EvalCtx, _state: &[f64], tau: &mut [f64], _dstate: &mut [f64]) -> Power {
        let w = ctx.omega[self.member];
        let t = self.torque(w);
        tau[self.member] -= t;
        Power {
            source_w: 0.0,
            loss_w: t * w,
        }
    }

    fn output_names(&self) -> Vec<String> {
        vec![format!("{}_torque_Nm", self.name)]
    }

    fn observe(&self, ctx: &EvalCtx, _state: &[f64], out: &mut [f64]) {
        out[0] = self.torque(ctx.omega[self.member]);
    }
}
