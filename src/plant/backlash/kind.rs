//! The `ElastoBacklash(...)` part kind.

#![allow(non_snake_case)] // field names carry their units

use super::ElastoBacklash;
use crate::scene::error::SceneError;
use crate::scene::part::{Part, PartCtx};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// An elastic backlash between `a` and `b`: a dead band of total width `lash_rad` in series with
/// a spring and a damper, with the torque law of Modelica's
/// `Modelica.Mechanics.Rotational.Components.ElastoBacklash` (see [`ElastoBacklash`]). The far
/// end may sit behind a gear of `ratio`; a member held by a `Ground` coupling makes it a
/// backlash against the housing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "ElastoBacklash", deny_unknown_fields)]
pub struct ElastoBacklashSpec {
    /// Part name.
    pub name: String,
    /// Near member (the twist `φ = θ_a − ratio·θ_b` grows with its angle).
    pub a: String,
    /// Far member.
    pub b: String,
    /// Stiffness c of the contact, N·m/rad.
    pub stiffness_Nm_per_rad: f64,
    /// Damping d of the contact, N·m·s/rad.
    pub damping_Nms_per_rad: f64,
    /// Total backlash b, rad: no torque while `|φ| ≤ b/2`.
    pub lash_rad: f64,
    /// Gear ratio between the far end and member `b`.
    #[serde(default = "default_ratio")]
    pub ratio: f64,
    /// Twist φ at the start, rad (Modelica's `phi_rel` start value).
    #[serde(default)]
    pub initial_twist_rad: f64,
}

fn default_ratio() -> f64 {
    1.0
}

impl Part for ElastoBacklashSpec {
    const KIND: &'static str = "ElastoBacklash";

    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, ctx: &mut PartCtx<'_>) -> Result<(), SceneError> {
        let a = ctx.member("a", &self.a)?;
        let b = ctx.member("b", &self.b)?;
        if a == b {
            return Err(ctx.err("b", "expected a member other than `a`"));
        }
        ctx.positive(
            "stiffness_Nm_per_rad",
            self.stiffness_Nm_per_rad,
            "stiffness in N·m/rad",
        )?;
        if !(self.damping_Nms_per_rad >= 0.0 && self.damping_Nms_per_rad.is_finite()) {
            return Err(ctx.err("damping_Nms_per_rad", "expected a damping >= 0 N·m·s/rad"));
        }
        ctx.positive(
            "lash_rad",
            self.lash_rad,
            "total backlash in rad (for none, use an ElasticShaft)",
        )?;
        if !self.ratio.is_finite() {
            return Err(ctx.err("ratio", "expected a finite ratio"));
        }
        if !self.initial_twist_rad.is_finite() {
            return Err(ctx.err("initial_twist_rad", "expected a finite twist in rad"));
        }
        ctx.add_force(ElastoBacklash::new(
            self.name.clone(),
            (a.index(), b.index(), self.ratio),
            self.stiffness_Nm_per_rad,
            self.damping_Nms_per_rad,
            self.lash_rad,
            self.initial_twist_rad,
        ));
        Ok(())
    }
}
