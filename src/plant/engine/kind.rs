//! The `Engine(...)` part kind: the scene's fields of an engine and how they build its model.

#![allow(non_snake_case)] // field names carry their units (`_Nm`, `_rpm`)

use super::{Engine, IdleControl};
use crate::math::LevelTable;
use crate::math::table::TableError;
use crate::scene::error::{SceneError, Step};
use crate::scene::part::{Part, PartCtx};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

const RPM: f64 = std::f64::consts::PI / 30.0;

/// An engine with a part-load map (see [`Engine`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "Engine", deny_unknown_fields)]
pub struct EngineSpec {
    /// Part name.
    pub name: String,
    /// Crankshaft member (engine and pump inertia).
    pub member: String,
    /// Throttle channel (0..1).
    pub throttle: String,
    /// Spark-cut channel (fraction of indicated torque removed at once).
    #[serde(default)]
    pub spark_cut: Option<String>,
    /// Channel of throttle taken off the driver's throttle by a controller.
    #[serde(default)]
    pub throttle_reduction: Option<String>,
    /// Full-load brake torque, (rpm, N·m).
    pub full_load_Nm_vs_rpm: Vec<(f64, f64)>,
    /// Friction torque, (rpm, N·m).
    pub friction_Nm_vs_rpm: Vec<(f64, f64)>,
    /// Part-load factor per throttle level: (throttle, [(rpm, factor)]).
    pub part_load: Vec<(f64, Vec<(f64, f64)>)>,
    /// Transport delay from throttle to torque, s (thesis sec. 4.3.1).
    #[serde(default)]
    pub dead_time_s: f64,
    /// First-order lag of the throttle-to-torque path, s.
    #[serde(default)]
    pub torque_lag_s: f64,
    /// Throttle before t = 0 (what the dead time reads at the start).
    #[serde(default)]
    pub initial_throttle: f64,
    /// Largest spark cut, fraction (the thesis: 30 %).
    #[serde(default = "default_spark_cut")]
    pub spark_cut_max: f64,
    /// Idle-speed controller, if any.
    #[serde(default)]
    pub idle: Option<IdleSpec>,
}

/// An idle-speed controller of an engine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct IdleSpec {
    /// Idle speed, rpm.
    pub speed_rpm: f64,
    /// Throttle per relative speed error.
    #[serde(default = "default_idle_gain")]
    pub gain: f64,
    /// Largest idle throttle.
    #[serde(default = "default_idle_max")]
    pub max_throttle: f64,
}

fn default_spark_cut() -> f64 {
    0.3
}
fn default_idle_gain() -> f64 {
    2.0
}
fn default_idle_max() -> f64 {
    0.2
}

impl Part for EngineSpec {
    const KIND: &'static str = "Engine";

    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, ctx: &mut PartCtx<'_>) -> Result<(), SceneError> {
        let m = ctx.member("member", &self.member)?;
        let thr = ctx.throttle_channel("throttle", &self.throttle)?;
        let cut = self
            .spark_cut
            .as_ref()
            .map(|c| ctx.channel("spark_cut", c))
            .transpose()?;
        let reduction = self
            .throttle_reduction
            .as_ref()
            .map(|c| ctx.channel("throttle_reduction", c))
            .transpose()?;
        let full = ctx.table("full_load_Nm_vs_rpm", &[], &self.full_load_Nm_vs_rpm, RPM)?;
        let fric = ctx.table("friction_Nm_vs_rpm", &[], &self.friction_Nm_vs_rpm, RPM)?;
        let mut levels = Vec::new();
        for (j, (level, curve)) in self.part_load.iter().enumerate() {
            if !(0.0..=1.0).contains(level) {
                return Err(ctx.err_in(
                    &[Step::Field("part_load"), Step::Index(j)],
                    "part_load",
                    format!("throttle levels must lie in 0..1, got {level}"),
                ));
            }
            let sub = [Step::Index(j), Step::Index(1)];
            levels.push((*level, ctx.table("part_load", &sub, curve, RPM)?));
        }
        let map = LevelTable::new(levels).map_err(|e| {
            // The levels are sorted first: point at the second entry of a repeated level.
            let mut path = vec![Step::Field("part_load")];
            let message = match e {
                TableError::NotIncreasing { x, .. } => {
                    let repeats = self
                        .part_load
                        .iter()
                        .enumerate()
                        .filter(|(_, (l, _))| *l == x);
                    path.extend(repeats.map(|(j, _)| Step::Index(j)).nth(1));
                    format!("each throttle level may appear once, but {x} appears twice")
                }
                other => format!("throttle levels: {other}"),
            };
            ctx.err_in(&path, "part_load", message)
        })?;
        for (field, v) in [
            ("dead_time_s", self.dead_time_s),
            ("torque_lag_s", self.torque_lag_s),
        ] {
            if v < 0.0 {
                return Err(ctx.err(field, format!("expected a time >= 0 s, got {v}")));
            }
        }
        if !(0.0..=1.0).contains(&self.spark_cut_max) {
            return Err(ctx.err(
                "spark_cut_max",
                format!("expected a fraction in 0..1, got {}", self.spark_cut_max),
            ));
        }
        let idle = self.idle.as_ref().map(|i| IdleControl {
            speed_rad_s: i.speed_rpm * RPM,
            gain: i.gain,
            max_throttle: i.max_throttle,
        });
        let mut engine = Engine::new(
            self.name.clone(),
            m.index(),
            full,
            fric,
            map,
            thr,
            cut,
            self.spark_cut_max,
            self.dead_time_s,
            self.torque_lag_s,
            self.initial_throttle,
            idle,
        );
        engine.throttle_reduction = reduction;
        ctx.add_force(engine);
        Ok(())
    }
}
