//! Channel dynamics kinds: a channel's `dynamics: Kind(...)`, an actuator model with states of its
//! own between the command a system sets and the value the parts see. The core's first-order lag
//! (thesis eq. 4.5) is one ([`crate::plant::dynamics`]); a plugin's register the same way
//! ([`crate::app::App::add_channel_dynamics`]).

use super::error::SceneError;
use super::item::Item;
use super::kinds::{Family, IntoSpec};
use crate::plant::ChannelDynamics;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::fmt::Debug;

/// A channel dynamics kind.
///
/// Its serde type also derives `schemars::JsonSchema` (its doc comments become the descriptions
/// of the scene's JSON Schema, see [`crate::scene::json_schema()`]).
pub trait Dynamics:
    DeserializeOwned + Serialize + schemars::JsonSchema + Clone + Debug + Send + Sync + 'static
{
    /// The name scenes write (`FirstOrderLag`).
    const KIND: &'static str;

    /// Checks the fields and makes the model; errors through `ctx` point at the field.
    fn build(&self, ctx: &DynamicsCtx<'_>) -> Result<Box<dyn ChannelDynamics>, SceneError>;
}

/// A channel dynamics kind as a scene holds it (the object-safe face of [`Dynamics`]).
pub trait DynamicsSpec: erased_serde::Serialize + Debug + Send + Sync {
    /// See [`Dynamics::build`].
    fn build(&self, ctx: &DynamicsCtx<'_>) -> Result<Box<dyn ChannelDynamics>, SceneError>;
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn DynamicsSpec>;
}

impl<T: Dynamics> DynamicsSpec for T {
    fn build(&self, ctx: &DynamicsCtx<'_>) -> Result<Box<dyn ChannelDynamics>, SceneError> {
        Dynamics::build(self, ctx)
    }
    fn clone_box(&self) -> Box<dyn DynamicsSpec> {
        Box::new(self.clone())
    }
}

/// The family of channel dynamics kinds.
pub struct DynamicsKinds;

impl Family for DynamicsKinds {
    type Spec = dyn DynamicsSpec;
    const ENUM: &'static str = "DynamicsSpec";
    const WHAT: &'static str = "channel dynamics kind";
    fn serialize(spec: &dyn DynamicsSpec) -> &dyn erased_serde::Serialize {
        spec
    }
    fn clone_spec(spec: &dyn DynamicsSpec) -> Box<dyn DynamicsSpec> {
        spec.clone_box()
    }
}

impl<T: Dynamics> IntoSpec<DynamicsKinds> for T {
    fn into_spec(self) -> Box<dyn DynamicsSpec> {
        Box::new(self)
    }
}

/// A channel's dynamics as the scene writes them.
pub type DynamicsEntry = super::kinds::Tagged<DynamicsKinds>;

/// Where a channel's dynamics are written, for errors, and the scene's control tick.
pub struct DynamicsCtx<'a> {
    pub(crate) item: Item<'a>,
    pub(crate) channel: &'a str,
    pub(crate) tick_s: f64,
}

impl DynamicsCtx<'_> {
    /// The channel's name.
    pub fn channel(&self) -> &str {
        self.channel
    }

    /// The scene's control tick, s (a model faster than the tick's Nyquist frequency is not
    /// seen by any controller, and makes the plant stiff for nothing).
    pub fn tick_s(&self) -> f64 {
        self.tick_s
    }

    /// An error in field `field` of the dynamics (reported as `channel.dynamics.field`).
    pub fn err(&self, field: &str, message: impl Into<String>) -> SceneError {
        self.item.err(field, message.into())
    }

    /// Checks that `v` (field `field`) is positive and finite; `what` says what it is.
    pub fn positive(&self, field: &str, v: f64, what: &str) -> Result<(), SceneError> {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(self.err(field, format!("expected a positive {what}, got {v}")))
        }
    }
}
