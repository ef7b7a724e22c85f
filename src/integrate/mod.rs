//! Time integration: an adaptive, error-controlled Dormand–Prince 5(4) method with dense output,
//! and root finding on that dense output for locating events.

pub mod dopri;
pub mod roots;

pub use dopri::{Dopri5, StepOutcome, Tolerance};
