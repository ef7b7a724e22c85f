//! Control kinds: what drives a shift (`actuator: Kind(...)` on a shift: the core's `OpenLoop`,
//! `Profiles` and `TorqueSensor`, a plugin's `ClutchToClutch`) and what runs beside the shifts
//! (`controllers: [Kind(...)]`, a plugin's lock-up slip control). Both are one trait, [`Control`],
//! registered in two families ([`ShiftStrategies`], [`Controllers`]).
//!
//! A use goes through two steps. At load, [`Control::resolve`] reads the scene through a typed
//! [`ResolveCtx`]: members, channels, friction elements (with their laws), the transmission's
//! gears with their locked sets and ratios, the shift it drives; every error is placed at the
//! field it is about. It returns an [`Attach`], the resolved use. When the world is built,
//! [`Attach::spawn`] inserts its components through a [`SpawnCtx`] (the shift's entity, the part
//! entities, trace columns), and [`Control::add_systems`] adds the kind's systems to the tick's
//! schedule once. At run time the systems read the part entities' readouts and send channel
//! commands ([`crate::sim::readouts`], [`crate::sim::commands`]); they never touch the plant.

use super::transmission::{GearId, Shift, Transmission};
use crate::network::{ForceId, FrictionId, MemberId, Network};
use crate::plant::{ChannelId, Channels, FrictionLaw, Signal};
use crate::record::{Column, Recording};
use crate::scene::error::{SceneError, Step};
use crate::scene::item::Item;
use crate::scene::kinds::{Family, IntoSpec};
use crate::scene::part::unknown;
use crate::sim::{ForceReadout, FrictionReadout, MemberReadout, PartHandle, Readout};
use bevy_ecs::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::fmt::Debug;

/// A kind of shift strategy or scene controller.
///
/// Its serde type also derives `schemars::JsonSchema` (its doc comments become the descriptions
/// of the scene's JSON Schema, see [`crate::scene::json_schema()`]).
pub trait Control:
    DeserializeOwned + Serialize + schemars::JsonSchema + Clone + Debug + Send + Sync + 'static
{
    /// The name scenes write (`OpenLoop`, `ClutchToClutch`, `LockupSlipControl`).
    const KIND: &'static str;

    /// Resolves the use: names to ids, parameters checked, errors placed through `ctx`.
    fn resolve(&self, ctx: &ResolveCtx<'_>) -> Result<Box<dyn Attach>, SceneError>;

    /// Adds the kind's systems to the tick's schedule, usually into `TickSet::Control` (once per
    /// run, however many uses the scene has).
    fn add_systems(schedule: &mut Schedule);
}

/// A resolved use of a [`Control`] kind, ready to be spawned into the world.
pub trait Attach: Send + Sync {
    /// Inserts the use's components and registers its trace columns.
    fn spawn(self: Box<Self>, ctx: &mut SpawnCtx<'_>);
}

/// A control kind as a scene holds it (the object-safe face of [`Control`]).
pub trait ControlSpec: erased_serde::Serialize + Debug + Send + Sync {
    /// See [`Control::resolve`].
    fn resolve(&self, ctx: &ResolveCtx<'_>) -> Result<Box<dyn Attach>, SceneError>;
    /// See [`Control::add_systems`].
    fn systems(&self) -> fn(&mut Schedule);
    /// The kind's name.
    fn kind(&self) -> &'static str;
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn ControlSpec>;
    /// The spec as `Any`, for code that knows the kind (the gain schedule reads `TorqueSensor`).
    fn as_any(&self) -> &dyn std::any::Any;
    /// The spec as mutable `Any`.
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
}

impl<T: Control> ControlSpec for T {
    fn resolve(&self, ctx: &ResolveCtx<'_>) -> Result<Box<dyn Attach>, SceneError> {
        Control::resolve(self, ctx)
    }
    fn systems(&self) -> fn(&mut Schedule) {
        T::add_systems
    }
    fn kind(&self) -> &'static str {
        T::KIND
    }
    fn clone_box(&self) -> Box<dyn ControlSpec> {
        Box::new(self.clone())
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

/// The family of shift strategies (`actuator:` of a shift).
pub struct ShiftStrategies;

/// The family of scene controllers (`controllers:` of a scene).
pub struct Controllers;

macro_rules! control_family {
    ($family:ty, $enum:literal, $what:literal) => {
        impl Family for $family {
            type Spec = dyn ControlSpec;
            const ENUM: &'static str = $enum;
            const WHAT: &'static str = $what;
            fn serialize(spec: &dyn ControlSpec) -> &dyn erased_serde::Serialize {
                spec
            }
            fn clone_spec(spec: &dyn ControlSpec) -> Box<dyn ControlSpec> {
                spec.clone_box()
            }
        }

        impl<T: Control> IntoSpec<$family> for T {
            fn into_spec(self) -> Box<dyn ControlSpec> {
                Box::new(self)
            }
        }
    };
}

control_family!(ShiftStrategies, "ActuatorSpec", "shift strategy");
control_family!(Controllers, "ControllerSpec", "controller");

/// A shift's actuator as the scene writes it.
pub type ActuatorEntry = crate::scene::kinds::Tagged<ShiftStrategies>;
/// A scene controller as the scene writes it.
pub type ControllerEntry = crate::scene::kinds::Tagged<Controllers>;

/// Where a part's torque is read: a force element's output or a friction element's torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TorqueReading {
    /// Output `output` of force element `force` (its readout's value at that index).
    Force {
        /// The force element.
        force: ForceId,
        /// Index among its outputs.
        output: usize,
    },
    /// The torque a friction element transmits.
    Friction(FrictionId),
}

/// What a control kind resolves with: the scene's network, channels and transmission by name,
/// the shift it drives (if it drives one) and its own place in the scene for errors.
pub struct ResolveCtx<'a> {
    pub(crate) item: Item<'a>,
    pub(crate) network: &'a Network,
    pub(crate) channels: &'a Channels,
    pub(crate) transmission: Option<&'a Transmission>,
    pub(crate) shift: Option<usize>,
    pub(crate) tick_s: f64,
}

impl ResolveCtx<'_> {
    /// An error in field `field` of this use.
    pub fn err(&self, field: &str, message: impl Into<String>) -> SceneError {
        self.item.err(field, message.into())
    }

    /// An error at `path` inside this use, reported as `use.label`.
    pub fn err_in(&self, path: &[Step], label: &str, message: impl Into<String>) -> SceneError {
        self.item.err_in(path, label, message.into())
    }

    /// An error about this use as a whole.
    pub fn err_here(&self, message: impl Into<String>) -> SceneError {
        self.item.err_item(message.into())
    }

    /// The control tick, s.
    pub fn tick_s(&self) -> f64 {
        self.tick_s
    }

    /// The network (read only).
    pub fn network(&self) -> &Network {
        self.network
    }

    /// The member named in `field`.
    pub fn member(&self, field: &str, name: &str) -> Result<MemberId, SceneError> {
        self.network.member_id(name).ok_or_else(|| {
            let known = self
                .network
                .members()
                .iter()
                .map(|m| m.name.as_str())
                .collect();
            self.err(field, unknown("member", name, known))
        })
    }

    /// The channel named in `field`.
    pub fn channel(&self, field: &str, name: &str) -> Result<ChannelId, SceneError> {
        self.channels.find(name).ok_or_else(|| {
            let known = self.channels.iter().map(|c| c.name.as_str()).collect();
            self.err(field, unknown("channel", name, known))
        })
    }

    /// The friction element named in `field`.
    pub fn friction(&self, field: &str, name: &str) -> Result<FrictionId, SceneError> {
        self.network.friction_id(name).ok_or_else(|| {
            let known = self
                .network
                .frictions()
                .iter()
                .map(|f| f.name.as_str())
                .collect();
            self.err(field, unknown("friction element", name, known))
        })
    }

    /// A friction element's law (its capacities, its inverse, its channel).
    pub fn law(&self, id: FrictionId) -> &dyn FrictionLaw {
        &*self.network[id].law
    }

    /// A friction element's name.
    pub fn friction_name(&self, id: FrictionId) -> &str {
        &self.network[id].name
    }

    /// Where the torque of the part named in `field` is read (a force element reporting
    /// `<part>_torque_Nm`, or a friction element).
    pub fn torque_of(&self, field: &str, part: &str) -> Result<TorqueReading, SceneError> {
        let column = format!("{part}_torque_Nm");
        for (i, f) in self.network.forces().iter().enumerate() {
            if let Some(k) = f.output_names().iter().position(|n| *n == column) {
                return Ok(TorqueReading::Force {
                    force: ForceId::new(i),
                    output: k,
                });
            }
        }
        if let Some(id) = self.network.friction_id(part) {
            return Ok(TorqueReading::Friction(id));
        }
        let parts: Vec<&str> = self.network.forces().iter().map(|f| f.name()).collect();
        Err(self.err(field, unknown("part with a torque output", part, parts)))
    }

    /// The scene's transmission, or an error saying this use needs one.
    pub fn transmission(&self) -> Result<&Transmission, SceneError> {
        self.transmission
            .ok_or_else(|| self.err_here("this needs the scene's `transmission`, which it lacks"))
    }

    /// The gear named in `field`.
    pub fn gear(&self, field: &str, name: &str) -> Result<GearId, SceneError> {
        let tx = self.transmission()?;
        tx.gear(name)
            .ok_or_else(|| self.err(field, unknown("gear", name, tx.gear_names())))
    }

    /// The ratio ω_input / ω_output of `gear` with its applied elements locked; `field` is
    /// blamed when the chart gives no single ratio.
    pub fn gear_ratio(
        &self,
        field: &str,
        gear: GearId,
        input: MemberId,
        output: MemberId,
    ) -> Result<f64, SceneError> {
        let tx = self.transmission()?;
        tx.ratio(self.network, gear, input, output)
            .map_err(|e| self.err(field, format!("gear `{}`: {e}", tx.gear_info(gear).name)))
    }

    /// The shift this use drives, or an error saying the kind drives a shift (for a kind used
    /// as a scene controller).
    pub fn shift(&self) -> Result<&Shift, SceneError> {
        match (self.transmission, self.shift) {
            (Some(tx), Some(i)) => Ok(&tx.shifts[i]),
            _ => Err(self.err_here(
                "this kind drives a shift: use it as a shift's `actuator`, not in `controllers`",
            )),
        }
    }

    /// An error unless this use is a scene controller (for a kind that drives no shift).
    pub fn scene_controller(&self) -> Result<(), SceneError> {
        if self.shift.is_some() {
            Err(self.err_here(
                "this kind is a scene controller: list it in `controllers`, not as a shift's \
                 `actuator`",
            ))
        } else {
            Ok(())
        }
    }

    /// An open-loop profile on the channel named in `channel_field`, driven by `profile` (field
    /// `profile_field`): the channel must exist, the signal be valid, and its peak stay within
    /// the channel's upper limit (for an apply pressure, the line pressure).
    pub fn profile(
        &self,
        channel_field: &[Step],
        profile_field: &[Step],
        label: &str,
        channel: &str,
        profile: &Signal,
    ) -> Result<OpenLoopProfile, SceneError> {
        let id = self.channels.find(channel).ok_or_else(|| {
            let known = self.channels.iter().map(|c| c.name.as_str()).collect();
            self.err_in(channel_field, label, unknown("channel", channel, known))
        })?;
        profile
            .validate()
            .map_err(|m| self.err_in(profile_field, label, m))?;
        let (_, peak) = profile.range();
        let max = self.channels.get(id).limits.1;
        if peak > max {
            let what = if channel.ends_with("_Pa") {
                "the line pressure"
            } else {
                "the channel's upper limit"
            };
            return Err(self.err_in(
                profile_field,
                label,
                format!(
                    "the profile commands up to {peak} on `{channel}`, above {what} of {max} \
                     (the channel's `max`); lower the profile or raise `max`"
                ),
            ));
        }
        Ok(OpenLoopProfile {
            channel: id,
            profile: profile.clone(),
        })
    }
}

/// Open-loop actuation: from the shift command on, `channel` follows `profile` (time since the
/// command).
#[derive(Debug, Clone)]
pub struct OpenLoopProfile {
    /// Channel driven.
    pub channel: ChannelId,
    /// Profile over time since the command.
    pub profile: Signal,
}

/// The profiles a shift starts at its command, on the shift's entity (the core's actuators
/// system starts them).
#[derive(Component, Debug, Clone, Default)]
pub struct CommandProfiles(pub Vec<OpenLoopProfile>);

/// The entities of the parts, by id (a resource of the world; systems map ids to entities here).
#[derive(Resource, Debug, Clone, Default)]
pub struct PartEntities {
    pub(crate) members: Vec<Entity>,
    pub(crate) frictions: Vec<Entity>,
    pub(crate) forces: Vec<Entity>,
    /// How many outputs each force element reports (the length of its readout).
    pub(crate) force_outputs: Vec<usize>,
}

impl PartEntities {
    /// A member's entity.
    pub fn member(&self, id: MemberId) -> Entity {
        self.members[id.index()]
    }
    /// A friction element's entity.
    pub fn friction(&self, id: FrictionId) -> Entity {
        self.frictions[id.index()]
    }
    /// A force element's entity.
    pub fn force(&self, id: ForceId) -> Entity {
        self.forces[id.index()]
    }
    /// A fresh readout for the part `handle` stands for (values zero until the plant step writes
    /// them).
    pub fn readout_of(&self, handle: PartHandle) -> Readout {
        match handle {
            PartHandle::Member(id) => Readout::Member(id, MemberReadout::default()),
            PartHandle::Friction(id) => Readout::Friction(id, FrictionReadout::default()),
            PartHandle::Force(id) => Readout::Force(
                id,
                ForceReadout {
                    values: vec![0.0; self.force_outputs[id.index()]],
                },
            ),
        }
    }

    /// Gives `entity`, the part `handle` stands for, a readout unless it has one; true if it gave
    /// one. The plant step writes the readouts of only these entities, so a part nobody reads
    /// costs nothing per tick.
    pub(crate) fn keep_readout(world: &mut World, entity: Entity, handle: PartHandle) -> bool {
        if world.entity(entity).contains::<Readout>() {
            return false;
        }
        let readout = world.resource::<PartEntities>().readout_of(handle);
        world.entity_mut(entity).insert(readout);
        true
    }

    /// The friction elements' ids, in network order.
    pub fn friction_ids(&self) -> impl Iterator<Item = FrictionId> + use<> {
        (0..self.frictions.len()).map(FrictionId::new)
    }
}

/// What a resolved use spawns with: its entity (the shift's, or a new one for a scene
/// controller), the part entities, and the recording for its trace columns.
pub struct SpawnCtx<'w> {
    pub(crate) world: &'w mut World,
    pub(crate) entity: Entity,
    pub(crate) tick_s: f64,
}

impl SpawnCtx<'_> {
    /// The use's entity: the shift's (it carries the core's [`super::ShiftPlan`]) or, for a
    /// scene controller, one of its own.
    pub fn entity(&self) -> Entity {
        self.entity
    }

    /// Inserts components on the use's entity.
    pub fn insert(&mut self, bundle: impl Bundle) {
        self.world.entity_mut(self.entity).insert(bundle);
    }

    /// The trace column of this name, registered now if no use registered it before (its value
    /// reads `NaN` until first set). Uses that name the same column share it: two shifts that
    /// command one clutch write one `<clutch>_pressure_command_Pa`, the one in progress last.
    pub fn column(&mut self, name: impl Into<String>) -> Column {
        self.world.resource_mut::<Recording>().column_named(name)
    }

    /// The part entities (to look up; a part's [`Readout`] is kept only once a use asks for it
    /// through [`SpawnCtx::read_member`], [`SpawnCtx::read_friction`] or
    /// [`SpawnCtx::read_force`]).
    pub fn parts(&self) -> &PartEntities {
        self.world.resource::<PartEntities>()
    }

    /// The entity of member `id`, with its [`Readout`] kept current from now on.
    pub fn read_member(&mut self, id: MemberId) -> Entity {
        let e = self.parts().member(id);
        self.keep_readout(e, PartHandle::Member(id))
    }

    /// The entity of friction element `id`, with its [`Readout`] kept current from now on.
    pub fn read_friction(&mut self, id: FrictionId) -> Entity {
        let e = self.parts().friction(id);
        self.keep_readout(e, PartHandle::Friction(id))
    }

    /// The entity of force element `id`, with its [`Readout`] kept current from now on.
    pub fn read_force(&mut self, id: ForceId) -> Entity {
        let e = self.parts().force(id);
        self.keep_readout(e, PartHandle::Force(id))
    }

    /// `entity` with its readout kept ([`PartEntities::keep_readout`]).
    fn keep_readout(&mut self, entity: Entity, handle: PartHandle) -> Entity {
        PartEntities::keep_readout(self.world, entity, handle);
        entity
    }

    /// The control tick, s.
    pub fn tick_s(&self) -> f64 {
        self.tick_s
    }

    /// The world, for resources of the plugin's own.
    pub fn world_mut(&mut self) -> &mut World {
        self.world
    }
}
