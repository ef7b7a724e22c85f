//! The source and load part kinds: `TorqueSource(...)` and `QuadraticLoad(...)`.

#![allow(non_snake_case)] // field names carry their units

use super::{QuadraticLoad, TorqueSource};
use crate::scene::error::SceneError;
use crate::scene::part::{Part, PartCtx};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A torque driven by a channel, reacting on the housing or on `reaction`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "TorqueSource", deny_unknown_fields)]
pub struct TorqueSourceSpec {
    /// Part name.
    pub name: String,
    /// Member driven.
    pub member: String,
    /// Member the reaction acts on; none for the housing.
    #[serde(default)]
    pub reaction: Option<String>,
    /// Torque channel, N·m.
    pub torque: String,
}

impl Part for TorqueSourceSpec {
    const KIND: &'static str = "TorqueSource";

    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, ctx: &mut PartCtx<'_>) -> Result<(), SceneError> {
        let member = ctx.member("member", &self.member)?;
        let reaction = self
            .reaction
            .as_ref()
            .map(|r| ctx.member("reaction", r))
            .transpose()?;
        let torque = ctx.channel("torque", &self.torque)?;
        ctx.add_force(TorqueSource {
            name: self.name.clone(),
            member: member.index(),
            reaction: reaction.map(|r| r.index()),
            torque,
        });
        Ok(())
    }
}

/// A speed-dependent load `c0·sat(ω) + c1·ω + c2·ω|ω|`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "QuadraticLoad", deny_unknown_fields)]
pub struct QuadraticLoadSpec {
    /// Part name.
    pub name: String,
    /// Member loaded.
    pub member: String,
    /// Constant (Coulomb) torque, N·m.
    #[serde(default)]
    pub c0_Nm: f64,
    /// Linear coefficient, N·m·s.
    #[serde(default)]
    pub c1_Nms: f64,
    /// Quadratic coefficient, N·m·s².
    #[serde(default)]
    pub c2_Nms2: f64,
    /// Speed over which the constant torque saturates in, rad/s.
    #[serde(default = "default_load_floor")]
    pub speed_floor_rad_s: f64,
}

fn default_load_floor() -> f64 {
    0.1
}

impl Part for QuadraticLoadSpec {
    const KIND: &'static str = "QuadraticLoad";

    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, ctx: &mut PartCtx<'_>) -> Result<(), SceneError> {
        let member = ctx.member("member", &self.member)?;
        ctx.positive(
            "speed_floor_rad_s",
            self.speed_floor_rad_s,
            "speed in rad/s",
        )?;
        ctx.add_force(QuadraticLoad {
            name: self.name.clone(),
            member: member.index(),
            c0: self.c0_Nm,
            c1: self.c1_Nms,
            c2: self.c2_Nms2,
            speed_floor_rad_s: self.speed_floor_rad_s,
        });
        Ok(())
    }
}
