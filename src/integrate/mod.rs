//! Time integration: adaptive, error-controlled one-step methods with dense output (the explicit
//! Dormand–Prince 5(4) and the linearly implicit ROS34PW2 for stiff plants, one interface in
//! [`Stepper`]), and root finding on that dense output for locating events.

pub mod dopri;
pub mod roots;
pub mod rosenbrock;
pub mod step_control;
pub mod stepper;

pub use dopri::{Dopri5, StepOutcome, Tolerance};
pub use rosenbrock::Rosenbrock;
pub use stepper::{Method, Stepper};
