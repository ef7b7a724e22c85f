//! Tyre with linear slip (thesis eqs 3.17–3.19) and the vehicle's road loads (eq. 3.13, 3.21).

mod kinds;
pub use kinds::{RoadLoadSpec, TyreSpec};

use super::force::{EvalCtx, ForceElement, Power};

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.81;

/// Longitudinal tyre force between a wheel member (rad/s) and the vehicle body (m/s):
/// `F = μ_s · s · m · g · cos β`, with slip `s = (ω r − v) / max(ω r, v)` (eqs 3.18/3.19 in one
/// expression). The denominator is floored at `slip_speed_floor_m_s` so that the force is defined at
/// standstill; `|μ_s · s|` is capped at `mu_max`.
#[derive(Debug, Clone)]
pub struct Tyre {
    /// Part name.
    pub name: String,
    /// Wheel member, rad/s.
    pub wheel: usize,
    /// Vehicle body member, m/s.
    pub body: usize,
    /// Rolling radius r_w, m.
    pub radius_m: f64,
    /// Slip slope μ_s (force coefficient per unit slip).
    pub slip_slope: f64,
    /// Cap on the force coefficient |μ_s·s|.
    pub mu_max: f64,
    /// Normal load m·g·cos β, N.
    pub normal_load_n: f64,
    /// Floor of the slip denominator, m/s.
    pub slip_speed_floor_m_s: f64,
}

impl Tyre {
    /// Slip s (eqs 3.18–3.19) at wheel speed `w` and vehicle speed `v`.
    #[inline]
    pub fn slip(&self, w: f64, v: f64) -> f64 {
        let wr = w * self.radius_m;
        let denom = wr.abs().max(v.abs()).max(self.slip_speed_floor_m_s);
        (wr - v) / denom
    }

    /// Tyre force on the body, N (eq. 3.17).
    #[inline]
    pub fn force(&self, w: f64, v: f64) -> f64 {
        let mu = (self.slip_slope * self.slip(w, v)).clamp(-self.mu_max, self.mu_max);
        mu * self.normal_load_n
    }
}

impl ForceElement for Tyre {
    fn name(&self) -> &str {
        &self.name
    }

    fn tick_changed_eval(&self) -> bool {
        false
    }

    fn members(&self) -> Vec<usize> {
        vec![self.wheel, self.body]
    }

    #[inline]
    fn eval(&self, ctx: &EvalCtx, _state: &[f64], tau: &mut [f64], _dstate: &mut [f64]) -> Power {
        let (w, v) = (ctx.omega[self.wheel], ctx.omega[self.body]);
        let f = self.force(w, v);
        tau[self.wheel] -= self.radius_m * f;
        tau[self.body] += f;
        Power {
            source_w: 0.0,
            loss_w: f * (w * self.radius_m - v),
        }
    }

    fn output_names(&self) -> Vec<String> {
        vec![
            format!("{}_force_N", self.name),
            format!("{}_slip", self.name),
        ]
    }

    fn observe(&self, ctx: &EvalCtx, _state: &[f64], out: &mut [f64]) {
        let (w, v) = (ctx.omega[self.wheel], ctx.omega[self.body]);
        out[0] = self.force(w, v);
        out[1] = self.slip(w, v);
    }
}

/// Road loads on the vehicle body: air drag `½ ρ C_d A v|v|`, rolling resistance
/// `C_rr m g cos β` (faded in linearly below `rolling_speed_floor_m_s` so that it is defined at
/// standstill) and the grade force `m g sin β`, which is stored as potential energy.
#[derive(Debug, Clone)]
pub struct RoadLoad {
    /// Part name.
    pub name: String,
    /// Vehicle body member, m/s.
    pub body: usize,
    /// Air density, kg/m³.
    air_density: f64,
    /// Drag coefficient C_d.
    drag_coefficient: f64,
    /// Frontal area, m².
    frontal_area_m2: f64,
    /// Speed below which rolling resistance fades to zero, m/s.
    rolling_speed_floor_m_s: f64,
    rolling_force_n: f64,
    grade_force_n: f64,
}

impl RoadLoad {
    /// Road loads on `body` of a vehicle of `mass_kg` on grade `grade_rad`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: String,
        body: usize,
        mass_kg: f64,
        air_density: f64,
        drag_coefficient: f64,
        frontal_area_m2: f64,
        rolling_resistance: f64,
        grade_rad: f64,
        rolling_speed_floor_m_s: f64,
    ) -> Self {
        RoadLoad {
            name,
            body,
            air_density,
            drag_coefficient,
            frontal_area_m2,
            rolling_speed_floor_m_s,
            // The grade is fixed for a run: its trigonometry is done once, not per evaluation.
            rolling_force_n: rolling_resistance * mass_kg * GRAVITY * grade_rad.cos(),
            grade_force_n: mass_kg * GRAVITY * grade_rad.sin(),
        }
    }

    /// Air drag plus rolling resistance (the dissipative part), N.
    #[inline]
    pub fn resistance(&self, v: f64) -> f64 {
        let air =
            0.5 * self.air_density * self.drag_coefficient * self.frontal_area_m2 * v * v.abs();
        let fade = (v / self.rolling_speed_floor_m_s).clamp(-1.0, 1.0);
        air + self.rolling_force_n * fade
    }

    /// Grade force, N.
    #[inline]
    pub fn grade_force(&self) -> f64 {
        self.grade_force_n
    }
}

impl ForceElement for RoadLoad {
    fn name(&self) -> &str {
        &self.name
    }

    fn tick_changed_eval(&self) -> bool {
        false
    }

    fn members(&self) -> Vec<usize> {
        vec![self.body]
    }

    fn state_names(&self) -> Vec<String> {
        vec![format!("{}_position_m", self.name)]
    }

    #[inline]
    fn eval(&self, ctx: &EvalCtx, _state: &[f64], tau: &mut [f64], dstate: &mut [f64]) -> Power {
        let v = ctx.omega[self.body];
        let resistance = self.resistance(v);
        tau[self.body] -= resistance + self.grade_force();
        dstate[0] = v;
        Power {
            source_w: 0.0,
            loss_w: resistance * v,
        }
    }

    fn stored_energy(&self, state: &[f64]) -> f64 {
        self.grade_force() * state[0]
    }

    fn output_names(&self) -> Vec<String> {
        vec![format!("{}_resistance_N", self.name)]
    }

    fn observe(&self, ctx: &EvalCtx, _state: &[f64], out: &mut [f64]) {
        out[0] = self.resistance(ctx.omega[self.body]) + self.grade_force();
    }
}
