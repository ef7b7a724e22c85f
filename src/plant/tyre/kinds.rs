//! The road-side part kinds: `Tyre(...)` (eqs 3.17–3.19) and `RoadLoad(...)` (drag, rolling
//! resistance, grade).

use super::{GRAVITY, RoadLoad, Tyre};
use crate::scene::error::SceneError;
use crate::scene::part::{Part, PartCtx};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A tyre with linear slip between a wheel and a body (eqs 3.17–3.19).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "Tyre", deny_unknown_fields)]
pub struct TyreSpec {
    /// Part name.
    pub name: String,
    /// Wheel member.
    pub wheel: String,
    /// The body it drives.
    pub body: String,
    /// Rolling radius, m.
    pub radius_m: f64,
    /// Force coefficient per unit slip in the linear range.
    pub slip_slope: f64,
    /// Largest force coefficient.
    pub mu_max: f64,
    /// Speed below which slip is taken relative to this speed instead, m/s.
    #[serde(default = "default_slip_floor")]
    pub slip_speed_floor_m_s: f64,
}

fn default_slip_floor() -> f64 {
    0.1
}

impl Part for TyreSpec {
    const KIND: &'static str = "Tyre";

    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, ctx: &mut PartCtx<'_>) -> Result<(), SceneError> {
        let wheel = ctx.member("wheel", &self.wheel)?;
        let body = ctx.body("body", &self.body)?;
        ctx.positive("radius_m", self.radius_m, "radius in m")?;
        ctx.positive("slip_slope", self.slip_slope, "slip slope")?;
        ctx.positive("mu_max", self.mu_max, "force coefficient")?;
        ctx.positive(
            "slip_speed_floor_m_s",
            self.slip_speed_floor_m_s,
            "speed in m/s",
        )?;
        let mass = ctx.inertia(body);
        let grade = ctx.grade_rad();
        ctx.add_force(Tyre {
            name: self.name.clone(),
            wheel: wheel.index(),
            body: body.index(),
            radius_m: self.radius_m,
            slip_slope: self.slip_slope,
            mu_max: self.mu_max,
            normal_load_n: mass * GRAVITY * grade.cos(),
            slip_speed_floor_m_s: self.slip_speed_floor_m_s,
        });
        Ok(())
    }
}

/// Air drag, rolling resistance and grade on a body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "RoadLoad", deny_unknown_fields)]
pub struct RoadLoadSpec {
    /// Part name.
    pub name: String,
    /// The body.
    pub body: String,
    /// Drag coefficient C_d.
    pub drag_coefficient: f64,
    /// Frontal area, m².
    pub frontal_area_m2: f64,
    /// Air density, kg/m³.
    #[serde(default = "default_air")]
    pub air_density_kg_m3: f64,
    /// Rolling-resistance coefficient.
    pub rolling_resistance: f64,
    /// Speed below which rolling resistance fades in linearly, m/s.
    #[serde(default = "default_roll_floor")]
    pub rolling_speed_floor_m_s: f64,
}

fn default_air() -> f64 {
    1.2
}
fn default_roll_floor() -> f64 {
    0.01
}

impl Part for RoadLoadSpec {
    const KIND: &'static str = "RoadLoad";

    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, ctx: &mut PartCtx<'_>) -> Result<(), SceneError> {
        let body = ctx.body("body", &self.body)?;
        for (field, v) in [
            ("drag_coefficient", self.drag_coefficient),
            ("frontal_area_m2", self.frontal_area_m2),
            ("air_density_kg_m3", self.air_density_kg_m3),
            ("rolling_resistance", self.rolling_resistance),
        ] {
            if v < 0.0 {
                return Err(ctx.err(field, format!("expected a value >= 0, got {v}")));
            }
        }
        ctx.positive(
            "rolling_speed_floor_m_s",
            self.rolling_speed_floor_m_s,
            "speed in m/s",
        )?;
        let mass = ctx.inertia(body);
        let grade = ctx.grade_rad();
        ctx.add_force(RoadLoad::new(
            self.name.clone(),
            body.index(),
            mass,
            self.air_density_kg_m3,
            self.drag_coefficient,
            self.frontal_area_m2,
            self.rolling_resistance,
            grade,
            self.rolling_speed_floor_m_s,
        ));
        Ok(())
    }
}
