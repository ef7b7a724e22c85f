//! Elastic shaft (thesis eq. 3.15): `T = k·φ + c·φ̇` with twist `φ = θ_a − r·θ_b`.

mod kind;
pub use kind::ElasticShaftSpec;

use super::force::{EvalCtx, ForceElement, Power};

/// A torsional spring and damper between members `a` and `b`. The ratio `r` lets the far end sit
/// behind a gear (the final drive) without a member of its own: it feels `r·T`.
#[derive(Debug, Clone)]
pub struct ElasticShaft {
    /// Part name.
    pub name: String,
    /// Driving-end member.
    pub a: usize,
    /// Driven-end member.
    pub b: usize,
    /// Ratio between the twist rate and the far member's speed (1 for a plain shaft).
    pub ratio: f64,
    /// Stiffness k, N·m/rad.
    pub stiffness: f64,
    /// Damping c, N·m·s/rad.
    pub damping: f64,
    /// Twist at the start, rad.
    pub initial_twist_rad: f64,
}

impl ElasticShaft {
    /// Shaft torque at twist `phi` and twist rate `phi_dot`, N·m.
    #[inline]
    pub fn torque(&self, phi: f64, phi_dot: f64) -> f64 {
        self.stiffness * phi + self.damping * phi_dot
    }

    #[inline]
    fn twist_rate(&self, omega: &[f64]) -> f64 {
        omega[self.a] - self.ratio * omega[self.b]
    }
}

impl ForceElement for ElasticShaft {
    fn name(&self) -> &str {
        &self.name
    }

    fn tick_changed_eval(&self) -> bool {
        false
    }

    fn members(&self) -> Vec<usize> {
        vec![self.a, self.b]
    }

    fn state_names(&self) -> Vec<String> {
        vec![format!("{}_twist_rad", self.name)]
    }

    fn initial_state(&self, _ctx: &EvalCtx, out: &mut [f64]) {
        out[0] = self.initial_twist_rad;
    }

    #[inline]
    fn eval(&self, ctx: &EvalCtx, state: &[f64], tau: &mut [f64], dstate: &mut [f64]) -> Power {
        let phi_dot = self.twist_rate(ctx.omega);
        let t = self.torque(state[0], phi_dot);
        dstate[0] = phi_dot;
        tau[self.a] -= t;
        tau[self.b] += self.ratio * t;
        Power {
            source_w: 0.0,
            loss_w: self.damping * phi_dot * phi_dot,
        }
    }

    fn stored_energy(&self, state: &[f64]) -> f64 {
        0.5 * self.stiffness * state[0] * state[0]
    }

    fn output_names(&self) -> Vec<String> {
        vec![format!("{}_torque_Nm", self.name)]
    }

    fn observe(&self, ctx: &EvalCtx, state: &[f64], out: &mut [f64]) {
        out[0] = self.torque(state[0], self.twist_rate(ctx.omega));
    }
}
