//! The closed-loop torque-sensor upshift controller of the thesis (ch. 4.3).
//!
//! * **Fill:** from the shift command until the on-coming clutch carries torque, the open-loop
//!   fill profile drives its pressure (the same fill as open loop, so both start the torque phase
//!   alike).
//! * **Torque phase:** the reference is a downward ramp from the measured output torque at the
//!   phase onset; a PID on `e = T_des − T_ds` (eq. 4.3) moves the pressure from its value at the
//!   onset. More pressure moves more torque through the on-coming clutch and *lowers* the output
//!   torque, so the pressure is `p_0 − u`.
//! * **Inertia phase:** the reference ramps from the measured torque at the onset towards the
//!   second-gear level, a fraction of the torque measured at the torque phase's onset; a second
//!   PID sets `p_0 + u` (here more clutch torque *raises* the output torque). Two engine
//!   controllers cut the engine torque on `e = ω_t − ω_ci + δ` (eq. 4.4): spark retard (instant,
//!   δ = 0) and throttle (through the engine's dead time and lag, δ < 0 so that it stops early).
//! * **Hand-back:** once the clutch locks, the pressure ramps to the holding pressure and any
//!   remaining engine torque cut ramps out over `handback_s`.

#![allow(non_snake_case)] // field names carry their units (`_Nm`, `_Pa`)

use super::pid::{Pid, PidConfig};
use super::reference::Ramp;
use super::sensor::{TorqueSensor, TorqueSensorSpec};
use crate::plant::Signal;
use crate::shift::ShiftStage;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Scene configuration of the closed-loop upshift.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UpshiftControlSpec {
    /// Pressure channel of the on-coming clutch, Pa.
    pub channel: String,
    /// Open-loop fill profile from the command until the torque phase (time since command).
    pub fill: Signal,
    /// The output-shaft torque sensor.
    pub sensor: TorqueSensorSpec,
    /// Torque-phase reference and pressure controller.
    pub torque_phase: PhaseControlSpec,
    /// Inertia-phase reference and pressure controller.
    pub inertia_phase: PhaseControlSpec,
    /// Spark-retard torque reduction (output: fraction of torque cut).
    #[serde(default)]
    pub spark: Option<EngineTorqueSpec>,
    /// Throttle torque reduction (output: throttle taken off the driver's).
    #[serde(default)]
    pub throttle: Option<EngineTorqueSpec>,
    /// Pressure held after the clutch locks, Pa.
    #[serde(default = "default_hold")]
    pub hold_pressure_Pa: f64,
    /// Time over which pressure and engine torque are handed back after the lock, s.
    #[serde(default = "default_handback")]
    pub handback_s: f64,
}

fn default_hold() -> f64 {
    800e3
}
fn default_handback() -> f64 {
    0.05
}

/// Reference ramp and PID of one phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PhaseControlSpec {
    /// Slope of the reference, N·m/s. Torque phase: signed (negative: downward). Inertia phase
    /// with a target: its magnitude, the direction points at the target.
    pub slope_Nm_per_s: f64,
    /// Where the ramp stops, as a fraction of the torque measured at the torque phase's onset
    /// (the second-gear level in the inertia phase).
    #[serde(default)]
    pub target_fraction: Option<f64>,
    /// Pressure controller: `e` in N·m, output in Pa.
    pub pid: PidConfig,
}

/// An engine torque-reduction controller on the on-coming clutch's slip (eq. 4.4), taken as
/// the slip still to go, `|ω_a − ω_b|`, so that it reads alike for a clutch (positive slip) and
/// a brake-type element (negative slip).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EngineTorqueSpec {
    /// Channel it drives (the engine's `spark_cut` or `throttle_reduction`).
    pub channel: String,
    /// Controller: `e = |slip| + δ` in rad/s, output the cut (0..1).
    pub pid: PidConfig,
    /// Bias δ, rad/s (negative stops the controller before the slip reaches zero).
    #[serde(default)]
    pub delta_rad_s: f64,
}

impl UpshiftControlSpec {
    /// Checks what parses but cannot work; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        self.fill.validate().map_err(|m| format!("fill: {m}"))?;
        self.sensor.validate().map_err(|m| format!("sensor: {m}"))?;
        for (name, p) in [
            ("torque_phase", &self.torque_phase),
            ("inertia_phase", &self.inertia_phase),
        ] {
            p.pid.validate().map_err(|m| format!("{name}.pid: {m}"))?;
            if !p.slope_Nm_per_s.is_finite() {
                return Err(format!("{name}.slope_Nm_per_s must be finite"));
            }
            if let Some(f) = p.target_fraction
                && !(f > 0.0 && f <= 2.0)
            {
                return Err(format!(
                    "{name}.target_fraction must lie in (0, 2], got {f}"
                ));
            }
        }
        for (name, e) in [("spark", &self.spark), ("throttle", &self.throttle)] {
            if let Some(e) = e {
                e.pid.validate().map_err(|m| format!("{name}.pid: {m}"))?;
            }
        }
        if self.hold_pressure_Pa.is_nan() || self.hold_pressure_Pa < 0.0 {
            return Err("hold_pressure_Pa must be >= 0".into());
        }
        if self.handback_s.is_nan() || self.handback_s < 0.0 {
            return Err("handback_s must be >= 0".into());
        }
        Ok(())
    }
}

/// What the controller reads at a tick.
#[derive(Debug, Clone, Copy)]
pub struct ControlInputs {
    /// Time, s.
    pub t_s: f64,
    /// Where the shift is.
    pub stage: ShiftStage,
    /// True output-shaft torque at the sensor, N·m (noise is added inside).
    pub torque_Nm: f64,
    /// Slip of the on-coming clutch `ω_t − ω_ci`, rad/s.
    pub slip_rad_s: f64,
    /// The pressure command in force now (from the fill profile or the last tick), Pa.
    pub pressure_now_Pa: f64,
}

/// What the controller commands for the coming tick (`None`: leave the channel alone).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ControlOutputs {
    /// Pressure command, Pa.
    pub pressure_Pa: Option<f64>,
    /// Spark cut, fraction of torque.
    pub spark_cut: Option<f64>,
    /// Throttle reduction.
    pub throttle_reduction: Option<f64>,
    /// Reference torque, N·m (NaN outside the torque and inertia phases).
    pub reference_Nm: f64,
    /// Filtered measured torque, N·m.
    pub measured_Nm: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Idle,
    Torque {
        ramp: Ramp,
        p0: f64,
    },
    Inertia {
        ramp: Ramp,
        p0: f64,
    },
    Handback {
        start_s: f64,
        pressure: f64,
        spark: f64,
        throttle: f64,
    },
}

/// Restarts a controller at a phase onset: no integral, no derivative history. The pressure
/// references start at the measured torque, so the error, and with it the output, starts near 0.
fn fresh(pid: &mut Pid) {
    *pid = Pid::new(*pid.config(), pid.dt_s());
}

/// The controller's state.
#[derive(Debug, Clone)]
pub struct UpshiftController {
    spec: UpshiftControlSpec,
    sensor: TorqueSensor,
    torque_pid: Pid,
    inertia_pid: Pid,
    spark_pid: Option<Pid>,
    throttle_pid: Option<Pid>,
    mode: Mode,
    torque_phase_onset_Nm: f64,
    last: ControlOutputs,
}

impl UpshiftController {
    /// A controller from a validated spec, ticking every `tick_s`.
    pub fn new(spec: UpshiftControlSpec, tick_s: f64) -> Self {
        let engine = |e: &Option<EngineTorqueSpec>| e.as_ref().map(|e| Pid::new(e.pid, tick_s));
        UpshiftController {
            sensor: TorqueSensor::new(&spec.sensor),
            torque_pid: Pid::new(spec.torque_phase.pid, tick_s),
            inertia_pid: Pid::new(spec.inertia_phase.pid, tick_s),
            spark_pid: engine(&spec.spark),
            throttle_pid: engine(&spec.throttle),
            mode: Mode::Idle,
            torque_phase_onset_Nm: f64::NAN,
            last: ControlOutputs::default(),
            spec,
        }
    }

    /// The configuration.
    pub fn spec(&self) -> &UpshiftControlSpec {
        &self.spec
    }

    /// The last outputs.
    pub fn outputs(&self) -> ControlOutputs {
        self.last
    }

    /// One control tick.
    pub fn tick(&mut self, i: ControlInputs) -> ControlOutputs {
        let measured = self.sensor.sample(i.t_s, i.torque_Nm);
        let t = i.t_s;
        // Phase changes, seen at the first tick in the new phase.
        match (self.mode, i.stage) {
            (Mode::Idle, ShiftStage::Torque) => {
                self.torque_phase_onset_Nm = measured;
                let ramp = Ramp::new(t, measured, self.spec.torque_phase.slope_Nm_per_s);
                fresh(&mut self.torque_pid);
                self.mode = Mode::Torque {
                    ramp,
                    p0: i.pressure_now_Pa,
                };
            }
            (Mode::Idle | Mode::Torque { .. }, ShiftStage::Inertia) => {
                if self.torque_phase_onset_Nm.is_nan() {
                    self.torque_phase_onset_Nm = measured;
                }
                let p = &self.spec.inertia_phase;
                let ramp = match p.target_fraction {
                    Some(f) => Ramp::towards(
                        t,
                        measured,
                        p.slope_Nm_per_s.abs(),
                        f * self.torque_phase_onset_Nm,
                    ),
                    None => Ramp::new(t, measured, p.slope_Nm_per_s),
                };
                fresh(&mut self.inertia_pid);
                for pid in [&mut self.spark_pid, &mut self.throttle_pid]
                    .into_iter()
                    .flatten()
                {
                    fresh(pid);
                }
                self.mode = Mode::Inertia {
                    ramp,
                    p0: i.pressure_now_Pa,
                };
            }
            (Mode::Torque { .. } | Mode::Inertia { .. }, ShiftStage::Locked | ShiftStage::Idle) => {
                self.mode = Mode::Handback {
                    start_s: t,
                    pressure: i.pressure_now_Pa,
                    spark: self.last.spark_cut.unwrap_or(0.0),
                    throttle: self.last.throttle_reduction.unwrap_or(0.0),
                };
            }
            _ => {}
        }
        let mut out = ControlOutputs {
            reference_Nm: f64::NAN,
            measured_Nm: measured,
            ..Default::default()
        };
        match self.mode {
            Mode::Idle => {}
            Mode::Torque { ramp, p0 } => {
                let reference = ramp.value(t);
                let u = self.torque_pid.update(reference, measured);
                out.reference_Nm = reference;
                out.pressure_Pa = Some(p0 - u);
            }
            Mode::Inertia { ramp, p0 } => {
                let reference = ramp.value(t);
                let u = self.inertia_pid.update(reference, measured);
                out.reference_Nm = reference;
                out.pressure_Pa = Some(p0 + u);
                // The slip still to go, whichever way the element slips: a brake-type on-coming
                // element (the 545RFE's 2C, held against the case) slips negative in the lower
                // gear and runs up to zero, a clutch slips positive and runs down to it.
                let slip_to_go = i.slip_rad_s.abs();
                if let (Some(pid), Some(spec)) = (self.spark_pid.as_mut(), &self.spec.spark) {
                    out.spark_cut = Some(
                        pid.update(slip_to_go + spec.delta_rad_s, 0.0)
                            .clamp(0.0, 1.0),
                    );
                }
                if let (Some(pid), Some(spec)) = (self.throttle_pid.as_mut(), &self.spec.throttle) {
                    let e = slip_to_go + spec.delta_rad_s;
                    // Past the bias the throttle is back where the driver has it.
                    let cut = if e > 0.0 {
                        pid.update(e, 0.0).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    out.throttle_reduction = Some(cut);
                }
            }
            Mode::Handback {
                start_s,
                pressure,
                spark,
                throttle,
            } => {
                let x = if self.spec.handback_s > 0.0 {
                    ((t - start_s) / self.spec.handback_s).min(1.0)
                } else {
                    1.0
                };
                out.pressure_Pa = Some(pressure + (self.spec.hold_pressure_Pa - pressure) * x);
                out.spark_cut = self.spec.spark.as_ref().map(|_| spark * (1.0 - x));
                out.throttle_reduction = self.spec.throttle.as_ref().map(|_| throttle * (1.0 - x));
                if x >= 1.0 {
                    self.mode = Mode::Idle;
                    self.torque_phase_onset_Nm = f64::NAN;
                }
            }
        }
        self.last = out;
        out
    }
}
