//! Shift quality (thesis sec. 4.1): the jerk integral (eq. 4.1) and the dissipated clutch energy
//! (eq. 4.2) over a time interval.

pub mod meter;
pub mod quality;

pub use meter::QualityMeter;
pub use quality::{PhaseQuality, jerk_integral, phase_quality};
