//! The `ElasticShaft(...)` part kind.

#![allow(non_snake_case)] // field names carry their units

use super::ElasticShaft;
use crate::scene::error::SceneError;
use crate::scene::part::{Part, PartCtx};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// An elastic shaft between `a` and `b` (eq. 3.15); the far end may sit behind a gear of `ratio`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "ElasticShaft", deny_unknown_fields)]
pub struct ElasticShaftSpec {
    /// Part name.
    pub name: String,
    /// Near member.
    pub a: String,
    /// Far member.
    pub b: String,
    /// Torsional stiffness, N·m/rad.
    pub stiffness_Nm_per_rad: f64,
    /// Torsional damping, N·m·s/rad.
    pub damping_Nms_per_rad: f64,
    /// Gear ratio between the shaft's far end and member `b`.
    #[serde(default = "default_ratio")]
    pub ratio: f64,
    /// Twist at the start, rad (0 when not given).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub initial_twist_rad: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn default_ratio() -> f64 {
    1.0
}

impl Part for ElasticShaftSpec {
    const KIND: &'static str = "ElasticShaft";

    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, ctx: &mut PartCtx<'_>) -> Result<(), SceneError> {
        let a = ctx.member("a", &self.a)?;
        let b = ctx.member("b", &self.b)?;
        ctx.positive(
            "stiffness_Nm_per_rad",
            self.stiffness_Nm_per_rad,
            "stiffness in N·m/rad",
        )?;
        if self.damping_Nms_per_rad < 0.0 {
            return Err(ctx.err("damping_Nms_per_rad", "expected a damping >= 0 N·m·s/rad"));
        }
        if !self.initial_twist_rad.is_finite() {
            return Err(ctx.err("initial_twist_rad", "expected a finite twist in rad"));
        }
        ctx.add_force(ElasticShaft {
            name: self.name.clone(),
            a: a.index(),
            b: b.index(),
            ratio: self.ratio,
            stiffness: self.stiffness_Nm_per_rad,
            damping: self.damping_Nms_per_rad,
            initial_twist_rad: self.initial_twist_rad,
        });
        Ok(())
    }
}
