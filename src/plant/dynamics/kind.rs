//! The `FirstOrderLag(...)` channel dynamics kind.

use super::{ChannelDynamics, FirstOrderLag};
use crate::scene::channel::{Dynamics, DynamicsCtx};
use crate::scene::error::SceneError;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A first-order lag between a channel's command and its value (the clutch actuator of thesis
/// eq. 4.5: `τ·dP/dt = P_cmd − P`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "FirstOrderLag", deny_unknown_fields)]
pub struct FirstOrderLagSpec {
    /// Time constant τ, s.
    pub time_constant_s: f64,
}

impl Dynamics for FirstOrderLagSpec {
    const KIND: &'static str = "FirstOrderLag";

    fn build(&self, ctx: &DynamicsCtx<'_>) -> Result<Box<dyn ChannelDynamics>, SceneError> {
        ctx.positive(
            "time_constant_s",
            self.time_constant_s,
            "time constant in s",
        )?;
        Ok(Box::new(FirstOrderLag {
            time_constant_s: self.time_constant_s,
        }))
    }
}
