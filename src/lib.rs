//! shiftlab: an entity-component-system plant framework for automatic-transmission drivetrains.

pub mod output;
