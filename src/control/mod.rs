//! Controllers of the torque-sensor upshift (thesis ch. 4) and their signal-processing parts.
//!
//! Primitives (plain Rust, no ECS):
//!
//! * [`pid`]: discrete parallel PID with limits, anti-windup, filtered derivative and
//!   bumpless reset (the thesis's pressure and engine-torque controllers);
//! * [`filters`]: five-sample moving average (ch. 4.3.2) and the exact first-order lag
//!   of the clutch actuator (eq. 4.5);
//! * [`noise`]: seeded band-limited white noise for the torque measurement (ch. 4.3.2);
//! * [`reference`](mod@reference): per-phase torque reference ramps (ch. 4.3.1);
//! * [`sensor`]: the output-shaft torque sensor with noise and moving average (ch. 4.3.2).
//!
//! The controller itself, [`upshift`], combines them: per-phase pressure PIDs against reference
//! ramps and the engine torque-reduction controllers; [`torque_sensor`] is its control kind
//! (`TorqueSensor(...)` on a shift): how it resolves, spawns and runs in the world;
//! [`adaptation`] is the law of its shift-to-shift adaptation (kiss pressure and feedforward
//! gains, once per shift, from what the controller observed of the last one).

pub mod adaptation;
pub mod filters;
pub mod noise;
pub mod pid;
pub mod reference;
pub mod sensor;
pub mod torque_sensor;
pub mod upshift;

pub use filters::{FirstOrderLag, MovingAverage};
pub use noise::{BandLimitedWhiteNoise, NoiseConfig};
pub use pid::{AntiWindup, DerivativeOn, Pid, PidConfig};
pub use reference::Ramp;
pub use sensor::{TorqueSensor, TorqueSensorSpec};
pub use upshift::{ControlInputs, ControlOutputs, UpshiftControlSpec, UpshiftController};
