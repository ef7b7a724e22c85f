//! Recording: what a run keeps of each tick. Columns are registered by name while the world is
//! built (by the core and by plugins alike) and written through typed handles ([`Column`],
//! [`ColumnBlock`]) by the systems that own them; a row is taken of every column's current value
//! at the end of each recorded tick. Below the simulation, shift logic, metrics and outputs: they
//! all write or read it, it knows none of them.

pub mod budget;
mod recording;
mod trace;

pub use recording::{Column, ColumnBlock, Recording, RowSink, StreamedTrace};
pub use trace::Trace;
