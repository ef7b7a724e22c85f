//! Scenes: the RON schema, its open enums (kinds that the core and plugins register), loading
//! with positioned errors, validation, resolving a scene once into what the world is spawned
//! from, and the scene format's JSON Schema for editors ([`json_schema()`]).

pub mod build;
pub mod channel;
pub mod error;
pub mod item;
pub mod json_schema;
pub mod kinds;
pub mod load;
pub mod origin;
pub mod part;
pub mod paths;
pub mod reference;
pub mod schedule;
pub mod schema;
pub mod start_speeds;
pub mod table_file;

pub use build::{Resolved, SensorIds};
pub use error::SceneError;
pub use json_schema::json_schema;
pub use load::{parse, parse_ron, read_ron, ron_options};
pub use origin::SceneOrigin;
pub use schema::Scene;

/// A scene as loaded: the scene as it runs (its gain schedule applied) and its resolution.
#[derive(Debug)]
pub struct Loaded {
    /// The scene.
    pub scene: Scene,
    /// What the world is spawned from.
    pub resolved: Resolved,
}
