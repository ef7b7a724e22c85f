//! Scenes: the RON schema, loading with positioned errors, validation and building the network.

pub mod build;
pub mod error;
pub mod load;
pub mod paths;
pub mod schedule;
pub mod schema;
pub mod start_speeds;
pub mod table_file;

pub use build::BuiltScene;
pub use error::SceneError;
pub use load::{load_file, load_str, parse, parse_ron, read_ron, rebuild, ron_options};
pub use schema::Scene;
