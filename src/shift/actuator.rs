//! The open-loop shift actuators, the core's simplest control kinds: at the shift command each of
//! the shift's channels follows its profile (the on-coming element's fill delay then eq. 3.46;
//! the off-going element's release ramp of a clutch-to-clutch shift).
//!
//! - `OpenLoop(channel: "clutch2_pressure_Pa", profile: Rise(delay_s: 0.1, p0: 650000, tau_s: 0.3))`
//! - `Profiles([("clutch_Pa", Rise(...)), ("brake_Pa", Ramp(...))])`

use super::control::{Attach, CommandProfiles, Control, OpenLoopProfile, ResolveCtx, SpawnCtx};
use crate::plant::Signal;
use crate::scene::error::{SceneError, Step};
use bevy_ecs::schedule::Schedule;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One channel driven open loop from the shift command on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OpenLoop {
    /// The channel driven (the on-coming element's apply pressure).
    pub channel: String,
    /// Its value over the time since the command.
    pub profile: Signal,
}

/// Several channels driven open loop at once, each by its profile (time since the command): the
/// off-going release and the on-coming apply of a clutch-to-clutch shift, with their overlap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Profiles(pub Vec<(String, Signal)>);

/// The profiles a shift starts at its command.
struct StartProfiles(Vec<OpenLoopProfile>);

impl Attach for StartProfiles {
    fn spawn(self: Box<Self>, ctx: &mut SpawnCtx<'_>) {
        ctx.insert(CommandProfiles(self.0));
    }
}

impl Control for OpenLoop {
    const KIND: &'static str = "OpenLoop";

    fn resolve(&self, ctx: &ResolveCtx<'_>) -> Result<Box<dyn Attach>, SceneError> {
        ctx.shift()?;
        let profile = ctx.profile(
            &[Step::Field("channel")],
            &[Step::Field("profile")],
            "profile",
            &self.channel,
            &self.profile,
        )?;
        Ok(Box::new(StartProfiles(vec![profile])))
    }

    /// The core's actuators system starts every shift's [`CommandProfiles`].
    fn add_systems(_: &mut Schedule) {}
}

impl Control for Profiles {
    const KIND: &'static str = "Profiles";

    fn resolve(&self, ctx: &ResolveCtx<'_>) -> Result<Box<dyn Attach>, SceneError> {
        ctx.shift()?;
        let profiles = self
            .0
            .iter()
            .enumerate()
            .map(|(k, (channel, profile))| {
                ctx.profile(
                    &[Step::Index(k), Step::Index(0)],
                    &[Step::Index(k), Step::Index(1)],
                    "profiles",
                    channel,
                    profile,
                )
            })
            .collect::<Result<_, _>>()?;
        Ok(Box::new(StartProfiles(profiles)))
    }

    fn add_systems(_: &mut Schedule) {}
}
