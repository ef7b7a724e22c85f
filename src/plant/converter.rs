//! Torque converter from capacity-factor and torque-ratio tables (thesis eqs 2.1–2.2):
//! `T_p = (ω_p / f_c(SR))²`, `T_t = f_t(SR) · T_p`, `SR = ω_t / ω_p`.

mod kind;
pub use kind::TorqueConverterSpec;

use super::force::{EvalCtx, ForceElement, Power};
use crate::math::Table1;

/// A hydrodynamic converter between a pump (impeller) member and a turbine member.
///
/// When the turbine runs faster than the pump (coasting, SR > 1) the flow reverses: the turbine
/// drives the pump through the same capacity table read at the inverse speed ratio, with torque
/// ratio 1 (a fluid coupling). The two branches mirror each other at SR = 1: the torque changes
/// sign there, by `2·(ω/f_c(1))²`, which a table with a large `f_c(1)` keeps small (about 9 N·m at
/// 4000 rpm for the default converter). A stalled turbine (SR = 0) is the table's first row.
#[derive(Debug, Clone)]
pub struct TorqueConverter {
    /// Part name.
    pub name: String,
    /// Pump member (on the engine side).
    pub pump: usize,
    /// Turbine member (gearbox input).
    pub turbine: usize,
    /// Capacity factor f_c, rad/s per √(N·m), over speed ratio.
    pub capacity: Table1,
    /// Torque ratio f_t over speed ratio.
    pub torque_ratio: Table1,
}

impl TorqueConverter {
    /// Pump torque (load on the pump) and turbine torque (drive on the turbine), N·m.
    #[inline]
    pub fn torques(&self, w_p: f64, w_t: f64) -> (f64, f64) {
        let (a_p, a_t) = (w_p.abs(), w_t.abs());
        if a_p < 1e-9 && a_t < 1e-9 {
            return (0.0, 0.0);
        }
        if w_p.is_nan() || w_t.is_nan() {
            // No branch below would take it (the mirror images would recurse for ever); the
            // plant's guards report the NaN with its time and member.
            return (f64::NAN, f64::NAN);
        }
        if w_p >= w_t {
            // Pump drives: normal flow.
            if w_p > 0.0 {
                let sr = (w_t / w_p).max(0.0);
                let k = w_p / self.capacity.eval(sr);
                let t_p = k * k;
                (t_p, self.torque_ratio.eval(sr) * t_p)
            } else {
                // Both turning backwards with the turbine faster backwards: mirror image.
                let (p, t) = self.torques(-w_p, -w_t);
                (-p, -t)
            }
        } else if w_t > 0.0 {
            // Turbine drives the pump (coasting): a coupling read at the inverse ratio.
            let sr = (w_p / w_t).max(0.0);
            let k = w_t / self.capacity.eval(sr);
            let t = k * k;
            (-t, -t)
        } else {
            let (p, t) = self.torques(-w_p, -w_t);
            (-p, -t)
        }
    }

    /// Applies the pump's absorbed and the turbine's delivered torque (eqs 2.1–2.2) to `tau`;
    /// returns the power lost in the fluid and the two torques, N·m.
    #[inline]
    fn apply(&self, ctx: &EvalCtx, tau: &mut [f64]) -> (Power, [f64; 2]) {
        let (w_p, w_t) = (ctx.omega[self.pump], ctx.omega[self.turbine]);
        let (t_p, t_t) = self.torques(w_p, w_t);
        tau[self.pump] -= t_p;
        tau[self.turbine] += t_t;
        let power = Power {
            source_w: 0.0,
            loss_w: t_p * w_p - t_t * w_t,
        };
        (power, [t_p, t_t])
    }
}

impl ForceElement for TorqueConverter {
    fn name(&self) -> &str {
        &self.name
    }

    fn tick_changed_eval(&self) -> bool {
        false
    }

    fn members(&self) -> Vec<usize> {
        vec![self.pump, self.turbine]
    }

    #[inline]
    fn eval(&self, ctx: &EvalCtx, _state: &[f64], tau: &mut [f64], _dstate: &mut [f64]) -> Power {
        self.apply(ctx, tau).0
    }

    fn output_names(&self) -> Vec<String> {
        vec![
            format!("{}_pump_torque_Nm", self.name),
            format!("{}_turbine_torque_Nm", self.name),
        ]
    }

    fn observe(&self, ctx: &EvalCtx, _state: &[f64], out: &mut [f64]) {
        let (t_p, t_t) = self.torques(ctx.omega[self.pump], ctx.omega[self.turbine]);
        out[0] = t_p;
        out[1] = t_t;
    }

    fn eval_observed(
        &self,
        ctx: &EvalCtx,
        _state: &[f64],
        tau: &mut [f64],
        _dstate: &mut [f64],
        out: &mut [f64],
    ) -> Power {
        let (power, torques) = self.apply(ctx, tau);
        [out[0], out[1]] = torques;
        power
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn converter() -> TorqueConverter {
        TorqueConverter {
            name: "tc".into(),
            pump: 0,
            turbine: 1,
            capacity: Table1::new(&[(0.0, 10.0), (0.9, 15.0), (1.0, 200.0)]).unwrap(),
            torque_ratio: Table1::new(&[(0.0, 2.0), (0.9, 1.0), (1.0, 1.0)]).unwrap(),
        }
    }

    #[test]
    fn stall_torque_follows_eq_2_1_and_2_2() {
        let (t_p, t_t) = converter().torques(200.0, 0.0);
        assert!((t_p - 400.0).abs() < 1e-12);
        assert!((t_t - 800.0).abs() < 1e-12);
    }

    #[test]
    fn continuous_through_speed_ratio_one_and_never_creates_power() {
        let c = converter();
        let below = c.torques(100.0, 100.0 - 1e-9);
        let above = c.torques(100.0, 100.0 + 1e-9);
        // Mirror images: the pump-driven branch and the coasting branch meet with opposite signs
        // at the capacity of SR = 1, (100 / 200)² = 0.25 N·m.
        assert!((below.0 - 0.25).abs() < 1e-6 && (above.0 + 0.25).abs() < 1e-6);
        assert!((below.1 - 0.25).abs() < 1e-6 && (above.1 + 0.25).abs() < 1e-6);
        for &(wp, wt) in &[(100.0, 50.0), (100.0, 130.0), (20.0, 300.0), (-50.0, -10.0)] {
            let (t_p, t_t) = c.torques(wp, wt);
            assert!(t_p * wp - t_t * wt >= -1e-9, "power created at {wp}, {wt}");
        }
    }
}
