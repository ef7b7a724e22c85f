//! The `TorqueConverter(...)` part kind.

use super::TorqueConverter;
use crate::scene::error::{SceneError, Step};
use crate::scene::part::{Part, PartCtx};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A torque converter from its capacity-factor and torque-ratio curves (eqs 2.1–2.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "TorqueConverter", deny_unknown_fields)]
pub struct TorqueConverterSpec {
    /// Part name.
    pub name: String,
    /// Pump member (the engine's).
    pub pump: String,
    /// Turbine member.
    pub turbine: String,
    /// f_c over speed ratio, rad/s per √(N·m).
    pub capacity_factor: Vec<(f64, f64)>,
    /// f_t over speed ratio.
    pub torque_ratio: Vec<(f64, f64)>,
}

impl Part for TorqueConverterSpec {
    const KIND: &'static str = "TorqueConverter";

    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, ctx: &mut PartCtx<'_>) -> Result<(), SceneError> {
        let pump = ctx.member("pump", &self.pump)?;
        let turbine = ctx.member("turbine", &self.turbine)?;
        let cap = ctx.table("capacity_factor", &[], &self.capacity_factor, 1.0)?;
        let tr = ctx.table("torque_ratio", &[], &self.torque_ratio, 1.0)?;
        for (field, table) in [("capacity_factor", &cap), ("torque_ratio", &tr)] {
            let (lo, hi) = table.x_range();
            if lo > 0.0 || hi < 1.0 {
                // At the breakpoint that falls short: the first one or the last one.
                let at = if lo > 0.0 {
                    0
                } else {
                    table.points().count() - 1
                };
                return Err(ctx.err_in(
                    &[Step::Field(field), Step::Index(at)],
                    field,
                    format!(
                        "the table must cover speed ratio 0..1 (first breakpoint at 0, last at 1 \
                         or beyond), it covers {lo}..{hi}"
                    ),
                ));
            }
        }
        if cap.points().any(|(_, y)| y <= 0.0) {
            return Err(ctx.err("capacity_factor", "capacity factors must be positive"));
        }
        ctx.add_force(TorqueConverter {
            name: self.name.clone(),
            pump: pump.index(),
            turbine: turbine.index(),
            capacity: cap,
            torque_ratio: tr,
        });
        Ok(())
    }
}
