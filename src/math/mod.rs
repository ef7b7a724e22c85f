//! Small numerical building blocks: lookup tables and the dense linear algebra of the network.

pub mod linalg;
pub mod serde_limit;
pub mod table;

pub use table::{LevelTable, Table1};
