//! shiftlab: an entity-component-system plant framework for automatic-transmission drivetrains.

pub mod batch;
pub mod control;
pub mod integrate;
pub mod math;
pub mod metrics;
pub mod network;
pub mod output;
pub mod plant;
pub mod scene;
pub mod shift;
pub mod sim;
