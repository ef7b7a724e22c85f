//! The plugin hook: shift strategies and controllers that crates outside the core register by
//! name, and that scenes name (`actuator: Strategy((name: "...", params: (...)))` on a shift, or
//! an entry of the scene's `controllers`). The core never names a plugin.
//!
//! A plugin implements [`Strategy`] and adds it to a [`Registry`]; its runner builds the world
//! with [`crate::sim::Simulation::with_registry`]. `attach` runs once per scene item that names
//! the strategy, after the world is complete (plant, shift entities, resources), so it can read
//! the network and insert components or resources; `add_systems` runs once per strategy used,
//! and puts its systems into the tick's sets ([`crate::sim::TickSet`]), usually `Control` and
//! `Actuators`. A scene that names a strategy no registry knows is an error naming it and the
//! registered ones, so the core's `shiftlab check` rejects plugin scenes instead of running them
//! without their controller.

use crate::scene::Scene;
use crate::scene::schema::PluginSpec;
use bevy_ecs::prelude::*;
use std::sync::Arc;

/// What a strategy is attached to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// A shift: its entity (carrying the core's [`super::ShiftPlan`]) and its index in
    /// `transmission.shifts`.
    Shift {
        /// The shift's entity.
        entity: Entity,
        /// Index in the scene's `transmission.shifts`.
        index: usize,
    },
    /// A scene-level controller: its index in the scene's `controllers`.
    Controller {
        /// Index in the scene's `controllers`.
        index: usize,
    },
}

/// A shift strategy or controller from a plugin crate.
pub trait Strategy: Send + Sync + 'static {
    /// The name scenes use for it.
    fn name(&self) -> &'static str;

    /// Attaches one use of the strategy: decode `spec.params`, look up members, channels and
    /// friction elements in the world's plant, and insert the components or resources its systems
    /// read. An `Err` message becomes a scene error at the naming item.
    fn attach(
        &self,
        world: &mut World,
        scene: &Scene,
        target: Target,
        spec: &PluginSpec,
    ) -> Result<(), String>;

    /// Adds the strategy's systems to the tick schedule (once, however many items use it).
    fn add_systems(&self, schedule: &mut Schedule);
}

/// The strategies a runner knows, by name.
#[derive(Clone, Default)]
pub struct Registry {
    strategies: Vec<Arc<dyn Strategy>>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.names()).finish()
    }
}

impl Registry {
    /// An empty registry (what the core's own binary uses).
    pub fn new() -> Self {
        Registry::default()
    }

    /// Adds a strategy; a later one of the same name replaces the earlier.
    pub fn register(&mut self, strategy: impl Strategy) -> &mut Self {
        let s: Arc<dyn Strategy> = Arc::new(strategy);
        self.strategies.retain(|x| x.name() != s.name());
        self.strategies.push(s);
        self
    }

    /// The strategy registered under `name`.
    pub fn get(&self, name: &str) -> Option<&Arc<dyn Strategy>> {
        self.strategies.iter().find(|s| s.name() == name)
    }

    /// Registered names, in registration order.
    pub fn names(&self) -> Vec<&'static str> {
        self.strategies.iter().map(|s| s.name()).collect()
    }
}

/// Decodes a plugin's parameters in the scene dialect (bare optional fields, unwrapped newtype
/// variants); missing parameters decode from `()`-less defaults as an error naming the plugin.
pub fn decode_params<T: serde::de::DeserializeOwned>(spec: &PluginSpec) -> Result<T, String> {
    let text = spec.params.as_ref().map_or("()", |p| p.get_ron());
    crate::scene::parse_ron::<T>(&format!("<{} params>", spec.name), text)
        .map_err(|e| e.to_string())
}
