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
//!
//! Two optional stages (issue 15), both off unless the spec asks for them (then the controller
//! runs exactly as described above):
//!
//! * **Fill control** ([`FillControlSpec`]): instead of the open-loop fill profile, a fill pulse
//!   at `pulse_pressure_Pa` for the fill time `t_f` the actuator model gives, then a hold at
//!   `p_h = p_kiss − hold_margin_Pa`, just below the kiss point. For a first-order lag of time
//!   constant τ (eqs 4.5–4.6) starting from `p(0)`, `t_f = τ·ln((P_pulse − p(0)) / (P_pulse − p_h))`;
//!   the last pulse tick is cut short through the lag's exact discrete response so the output
//!   lands on `p_h`. At `torque_phase_at_s` after the command the controller starts the torque
//!   phase itself (its reference and feedforward) from the hold.
//! * **Model-based feedforward** ([`FeedforwardSpec`]): the reference output torque `T_des` is
//!   mapped to an on-coming clutch torque through the gear's static torque gain (torque phase
//!   `T_c = (T_des − T_0)/g_TP`, inertia phase `T_c = T_des/g_IP`), to the pressure at the
//!   actuator's output through the friction law's inverse
//!   ([`FrictionLaw::command_for_torque`], eqs 3.29–3.30 inverted), and to the command through
//!   the inverse of the actuator model (for the lag of eq. 4.5, `u = p_ref + τ·ṗ_ref`). The
//!   PID only corrects around it; its limits follow the feedforward so the sum stays within
//!   `[0, p_line]` and the integrator stops winding at either end; its reference is delayed by
//!   the moving average's group delay `(n − 1)/2` ticks, so the error does not read the filter's
//!   lag as a tracking error.

#![allow(non_snake_case)] // field names carry their units (`_Nm`, `_Pa`)

use super::filters::FirstOrderLag;
use super::pid::{Pid, PidConfig};
use super::reference::Ramp;
use super::sensor::{TorqueSensor, TorqueSensorSpec};
use crate::plant::Signal;
use crate::plant::friction::{Direction, FrictionLaw};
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
    /// The controller's model of the on-coming element's actuator (what fill control and the
    /// feedforward invert). Needed by either; without them unused.
    #[serde(default)]
    pub actuator_model: Option<ActuatorModelSpec>,
    /// Fill control: a fill pulse and a hold just below the kiss point instead of the `fill`
    /// profile (which then only names the channel's profile for runs without it).
    #[serde(default)]
    pub fill_control: Option<FillControlSpec>,
    /// Model-based feedforward of the pressure in the torque and inertia phases.
    #[serde(default)]
    pub feedforward: Option<FeedforwardSpec>,
    /// A floor under the inertia phase's progress: the reference rises while the slip lags a
    /// straight-line slip trajectory to zero, so that the phase ends at every load.
    #[serde(default)]
    pub sync: Option<SyncSpec>,
}

/// The inertia phase's synchronisation floor. The reference ramp of the thesis ends at a
/// fraction of the torque-phase onset torque; at light load that leaves so little clutch torque
/// above the turbine's that the slip creeps (or, as the converter's torque rises with the falling
/// turbine speed, stalls). The floor adds `gain·max(0, |s| − s_ref(t))` to the output-torque
/// reference, `s_ref(t) = s_0·(1 − (t − t_0)/duration)` the straight line from the slip `s_0` at
/// the phase's onset `t_0` to zero, continued below zero after `duration`: while the slip keeps
/// ahead of the line the reference is the thesis's ramp, and once it lags, the reference grows
/// with the lag, without bound after `duration`, until the element locks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SyncSpec {
    /// Time the slip trajectory takes from the onset slip to zero, s (> 0).
    pub duration_s: f64,
    /// Output-torque reference added per rad/s of slip behind the trajectory, N·m/(rad/s) (≥ 0).
    pub gain_Nm_per_rad_s: f64,
}

impl SyncSpec {
    /// The floor's addition to the reference at `t_s` for slip `slip_rad_s` (either sign), the
    /// phase having begun at `start_s` with slip `onset_slip_rad_s` (its magnitude), N·m.
    pub fn reference_lift_Nm(
        &self,
        t_s: f64,
        start_s: f64,
        onset_slip_rad_s: f64,
        slip_rad_s: f64,
    ) -> f64 {
        let line = onset_slip_rad_s * (1.0 - (t_s - start_s).max(0.0) / self.duration_s);
        let lag = slip_rad_s.abs() - line;
        if lag > 0.0 {
            self.gain_Nm_per_rad_s * lag
        } else {
            0.0
        }
    }
}

/// The controller's model of the actuator between its pressure command and the on-coming
/// element's pressure (the channel's value the friction law reads).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ActuatorModelSpec {
    /// Time constant τ of the first-order lag from command to output (eqs 4.5–4.6), s; 0 for an
    /// actuator the controller takes as instantaneous.
    #[serde(default)]
    pub time_constant_s: f64,
    /// The command at which the element reaches its kiss point (starts to carry torque), Pa.
    pub kiss_pressure_Pa: f64,
    /// The highest command (the line pressure), Pa: the feedforward and the PID stop there.
    pub line_pressure_Pa: f64,
    /// The steady command minus the channel's value, Pa: 0 where the channel carries the
    /// commanded pressure (the friction law holds the kiss point), the kiss pressure where the
    /// channel is the net pressure on the pack behind a return spring (the hydraulic actuator).
    #[serde(default)]
    pub command_offset_Pa: f64,
    /// Fill time at the pulse, from rest, s: given for an actuator whose fill is not a lag (a
    /// piston chamber filling through an orifice); without it the lag's `t_f` is computed.
    #[serde(default)]
    pub fill_time_s: Option<f64>,
}

/// Fill control: pulse, then hold below the kiss point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FillControlSpec {
    /// The fill pulse's command, Pa (normally the line pressure).
    pub pulse_pressure_Pa: f64,
    /// The hold sits this far below the model's kiss pressure, Pa (> 0).
    pub hold_margin_Pa: f64,
    /// Time after the shift command at which the controller starts the torque phase, s.
    pub torque_phase_at_s: f64,
}

/// Model-based feedforward: the output-torque reference through the gear's static torque
/// gains, the friction law's inverse and the actuator model's inverse.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FeedforwardSpec {
    /// Torque phase: change of the output torque per N·m of on-coming clutch torque (the
    /// lower gear locked: the difference of the element's two members' speed ratios to the
    /// output, `(ω_b − ω_a)/ω_out`; −(3.00 − 1.67) = −1.33 for the 45RFE's clutch 2).
    pub torque_phase_gain: f64,
    /// Inertia phase: output torque per N·m of on-coming clutch torque (the off-going element
    /// free: the speed ratio of the element's driven member to the output, 1.67 for clutch 2).
    pub inertia_phase_gain: f64,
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
        if let Some(m) = &self.actuator_model {
            if !(m.time_constant_s >= 0.0 && m.time_constant_s.is_finite()) {
                return Err("actuator_model.time_constant_s must be finite and >= 0".into());
            }
            if !(m.kiss_pressure_Pa >= 0.0 && m.kiss_pressure_Pa < m.line_pressure_Pa) {
                return Err("actuator_model: need 0 <= kiss_pressure_Pa < line_pressure_Pa".into());
            }
            if !m.command_offset_Pa.is_finite() {
                return Err("actuator_model.command_offset_Pa must be finite".into());
            }
            if let Some(f) = m.fill_time_s
                && !(f >= 0.0 && f.is_finite())
            {
                return Err("actuator_model.fill_time_s must be finite and >= 0".into());
            }
        }
        if let Some(f) = &self.fill_control {
            let Some(m) = &self.actuator_model else {
                return Err("fill_control needs an actuator_model".into());
            };
            if !(f.hold_margin_Pa > 0.0 && f.hold_margin_Pa <= m.kiss_pressure_Pa) {
                return Err("fill_control.hold_margin_Pa must lie in (0, kiss_pressure_Pa]".into());
            }
            if !(f.pulse_pressure_Pa > m.kiss_pressure_Pa - f.hold_margin_Pa
                && f.pulse_pressure_Pa <= m.line_pressure_Pa)
            {
                return Err(
                    "fill_control.pulse_pressure_Pa must lie above the hold and at most the line pressure"
                        .into(),
                );
            }
            if !(f.torque_phase_at_s >= 0.0 && f.torque_phase_at_s.is_finite()) {
                return Err("fill_control.torque_phase_at_s must be finite and >= 0".into());
            }
        }
        if let Some(f) = &self.feedforward {
            if self.actuator_model.is_none() {
                return Err("feedforward needs an actuator_model".into());
            }
            if !(f.torque_phase_gain.is_finite() && f.torque_phase_gain != 0.0) {
                return Err("feedforward.torque_phase_gain must be finite and nonzero".into());
            }
            if !(f.inertia_phase_gain.is_finite() && f.inertia_phase_gain != 0.0) {
                return Err("feedforward.inertia_phase_gain must be finite and nonzero".into());
            }
        }
        if let Some(sync) = &self.sync
            && !(sync.duration_s > 0.0
                && sync.duration_s.is_finite()
                && sync.gain_Nm_per_rad_s >= 0.0
                && sync.gain_Nm_per_rad_s.is_finite())
        {
            return Err(
                "sync: need a finite duration_s > 0 and a finite gain_Nm_per_rad_s >= 0".into(),
            );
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
    /// The channel's value after the actuator's dynamics (what the element sees), Pa. Read
    /// only by fill control, to start its actuator model where the actuator is.
    pub pressure_output_Pa: f64,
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
    /// Fill control's pulse and hold, from the command at `start_s`.
    Fill {
        start_s: f64,
    },
    Torque {
        ramp: Ramp,
        p0: f64,
    },
    Inertia {
        ramp: Ramp,
        p0: f64,
        /// |slip| at the onset, rad/s (the sync floor's trajectory starts there).
        onset_slip: f64,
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
    /// The on-coming element's friction law (the feedforward inverts it).
    law: Option<Box<dyn FrictionLaw>>,
    /// Whether the fill pulse has ended.
    pulse_done: bool,
    /// The fill time of the current fill, s (NaN before one).
    fill_time_s: f64,
    tick_s: f64,
    /// What the controller saw of each fill-controlled shift, for shift-to-shift adaptation
    /// ([`super::adaptation`]); read after a run, never read by the controller itself.
    observations: Vec<ShiftObservation>,
    /// The actuator model stepped with every command from the fill's start on (command terms:
    /// the model's output plus its command offset), Pa: what fill control lands on the hold
    /// and what the adaptation's observations read.
    observer: Option<FirstOrderLag>,
    /// The observer's value a tick ago, Pa.
    observer_before: f64,
}

/// Sums over the ticks of one phase in which the feedforward and its correcting PID both act:
/// what the shift-to-shift adaptation reads the feedforward's errors from.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CorrectionSums {
    /// Σ (u_ff − p_kiss): the feedforward command above the controller's kiss belief, Pa·ticks.
    pub feedforward_above_kiss_Pa: f64,
    /// Σ (u − u_ff): the PID's correction of the command (positive: the plant needed more
    /// pressure than the feedforward gave), Pa·ticks.
    pub correction_Pa: f64,
    /// Σ x²: x the on-coming clutch torque the controller's models give (its actuator model's
    /// output above the kiss belief through the friction law), N²·m²·ticks.
    pub clutch_torque_sq_Nm2: f64,
    /// Σ x·y: y the measured output torque's change the clutch torque makes (torque phase: the
    /// measured torque minus its value at the phase's onset; inertia phase: the measured
    /// torque), N²·m²·ticks. `Σxy / Σx²` is the torque gain that best explains the measured
    /// torque by the modelled clutch torque (least squares).
    pub clutch_times_output_Nm2: f64,
    /// Ticks summed.
    pub ticks: usize,
}

impl CorrectionSums {
    fn add(&mut self, u_ff: f64, u: f64, kiss: f64, clutch_Nm: f64, output_Nm: f64) {
        self.feedforward_above_kiss_Pa += u_ff - kiss;
        self.correction_Pa += u - u_ff;
        if clutch_Nm.is_finite() && output_Nm.is_finite() {
            self.clutch_torque_sq_Nm2 += clutch_Nm * clutch_Nm;
            self.clutch_times_output_Nm2 += clutch_Nm * output_Nm;
        }
        self.ticks += 1;
    }
}

/// What the controller saw of one shift under fill control (a TCU's per-shift adaptation
/// record). Times in s of simulated time, pressures in Pa of command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftObservation {
    /// The shift command (the fill's start), s.
    pub command_s: f64,
    /// Where the controller planned the torque phase: command + `torque_phase_at_s`, s.
    pub planned_torque_phase_s: f64,
    /// The first tick at which the on-coming element was seen carrying torque (the shift's
    /// stage turned to the torque or inertia phase), s; NaN if it never did.
    pub onset_s: f64,
    /// The controller's actuator model's output, in command terms, at that tick: the pressure
    /// at which, by the model, the element began to carry torque (Pa; NaN without onset).
    pub modelled_pressure_at_onset_Pa: f64,
    /// The kiss pressure the controller believed in this shift, Pa.
    pub kiss_belief_Pa: f64,
    /// The fill time the controller used, s.
    pub fill_time_s: f64,
    /// Whether the actuator model predicts the fill's pressure (a lag whose fill time it
    /// computes); false where the model is given a fill time (`fill_time_s`, a piston filling
    /// through an orifice), whose pressure during the fill the model does not know.
    pub model_predicts_fill: bool,
    /// The torque phase's feedforward and correction.
    pub torque_phase: CorrectionSums,
    /// The inertia phase's feedforward and correction.
    pub inertia_phase: CorrectionSums,
}

impl ShiftObservation {
    /// Onset minus plan, s: positive when the element engaged late (underfill), negative when
    /// it engaged before the planned torque phase (overfill, a tie-up of the fill).
    pub fn delay_s(&self) -> f64 {
        self.onset_s - self.planned_torque_phase_s
    }
}

/// The lag's fill time (eqs 4.5–4.6): how long a command `pulse` takes to move the output from
/// `from` to `to` through a first-order lag of time constant `tau_s`, s:
/// `t_f = τ·ln((pulse − from) / (pulse − to))`; 0 when `from ≥ to`, infinite when the pulse
/// does not exceed `to`.
pub fn lag_fill_time_s(tau_s: f64, pulse: f64, from: f64, to: f64) -> f64 {
    if from >= to {
        0.0
    } else if pulse <= to {
        f64::INFINITY
    } else {
        tau_s * ((pulse - from) / (pulse - to)).ln()
    }
}

/// The inverse of a first-order lag (eq. 4.5, `τ·ṗ + p = u`): the command that makes the
/// output follow `p_ref` with slope `p_ref_dot` (Pa/s), `u = p_ref + τ·ṗ_ref`, Pa.
pub fn lag_inverse(tau_s: f64, p_ref: f64, p_ref_dot: f64) -> f64 {
    p_ref + tau_s * p_ref_dot
}

/// The command `u_ff + sign·v` with the PID's correction v (`sign` −1 where more pressure lowers
/// the measured torque, the torque phase; +1 where it raises it, the inertia phase), v limited
/// so that the command stays within `[0, line]`: the anti-windup at line pressure and at zero.
fn corrected(pid: &mut Pid, reference: f64, measured: f64, u_ff: f64, line: f64, sign: f64) -> f64 {
    let c = *pid.config();
    let (low, high) = if sign > 0.0 {
        (-u_ff, line - u_ff)
    } else {
        (u_ff - line, u_ff)
    };
    u_ff + sign * pid.update_within(reference, measured, c.u_min.max(low), c.u_max.min(high))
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
            law: None,
            pulse_done: false,
            fill_time_s: f64::NAN,
            tick_s,
            spec,
            observations: Vec::new(),
            observer: None,
            observer_before: f64::NAN,
        }
    }

    /// What the controller saw of each shift it filled under fill control, in order.
    pub fn observations(&self) -> &[ShiftObservation] {
        &self.observations
    }

    /// The controller with the on-coming element's friction law, which the feedforward inverts.
    pub fn with_law(mut self, law: Box<dyn FrictionLaw>) -> Self {
        self.law = Some(law);
        self
    }

    /// The fill time fill control computed at the last command, s (NaN without fill control).
    pub fn fill_time_s(&self) -> f64 {
        self.fill_time_s
    }

    /// The hold command of fill control, `p_kiss − margin`, Pa.
    fn hold_pressure(&self) -> f64 {
        match (&self.spec.actuator_model, &self.spec.fill_control) {
            (Some(m), Some(f)) => m.kiss_pressure_Pa - f.hold_margin_Pa,
            _ => f64::NAN,
        }
    }

    /// Group delay of the sensor's moving average, s: `(n − 1)/2` ticks.
    /// The actuator model's line pressure, Pa (a feedforward comes with a model: validated).
    fn line_pressure_pa(&self) -> f64 {
        self.spec
            .actuator_model
            .expect("validated")
            .line_pressure_Pa
    }

    fn filter_delay_s(&self) -> f64 {
        self.spec.sensor.moving_average.saturating_sub(1) as f64 * 0.5 * self.tick_s
    }

    /// The feedforward command for a clutch torque `t_c` (N·m) changing at `t_c_dot` (N·m/s) at
    /// slip `slip` (rad/s): the friction law's inverse, plus the model's offset, through the
    /// actuator's inverse, limited to `[0, p_line]`. `None` without a feedforward.
    fn feedforward(&self, t_c: f64, t_c_dot: f64, slip: f64) -> Option<f64> {
        self.spec.feedforward?;
        let (m, law) = (self.spec.actuator_model.as_ref()?, self.law.as_ref()?);
        let dir = Direction::from_sign(slip);
        let s = if slip.is_finite() {
            Some(slip.abs())
        } else {
            None
        };
        let t_c = t_c.max(0.0);
        let p = law.command_for_torque(dir, t_c, s)?;
        // dp/dT_c of the law at this slip, by a forward difference of 1 N·m (the law is
        // affine in the pressure, so this is exact for a wet clutch).
        let dp_dt = law.command_for_torque(dir, t_c + 1.0, s)? - p;
        let mut u = lag_inverse(m.time_constant_s, p, dp_dt * t_c_dot) + m.command_offset_Pa;
        // The controller's kiss belief, not the law's: the zero-torque command is the model's
        // kiss pressure. For a model consistent with the law (kiss = command offset + the law's
        // zero-torque pressure, every shipped scene) the shift is exactly 0 and left out, so the
        // command is bit for bit the law's; a belief off the law (a kiss pressure 30 % off, as
        // the shift-to-shift adaptation starts from) moves the whole feedforward with it.
        let belief =
            m.kiss_pressure_Pa - m.command_offset_Pa - law.command_for_torque(dir, 0.0, s)?;
        if belief != 0.0 {
            u += belief;
        }
        Some(u.clamp(0.0, m.line_pressure_Pa))
    }

    /// Starts the torque phase at `t` from `measured`, with `p0` the command in force.
    fn start_torque_phase(&mut self, t: f64, measured: f64, p0: f64) {
        self.torque_phase_onset_Nm = measured;
        let ramp = Ramp::new(t, measured, self.spec.torque_phase.slope_Nm_per_s);
        fresh(&mut self.torque_pid);
        self.mode = Mode::Torque { ramp, p0 };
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
        // The onset of the torque transfer, seen as the stage's turn (an observation only).
        if matches!(i.stage, ShiftStage::Torque | ShiftStage::Inertia)
            && let Some(observer) = &self.observer
            && let Some(o) = self.observations.last_mut()
            && o.onset_s.is_nan()
        {
            o.onset_s = t;
            // The element began to carry torque within the last tick (the stage turns at the
            // first tick after the event): the model's pressure at the tick's middle.
            o.modelled_pressure_at_onset_Pa = 0.5 * (self.observer_before + observer.value());
        }
        // Phase changes, seen at the first tick in the new phase.
        match (self.mode, i.stage) {
            (Mode::Idle, ShiftStage::Fill) if self.spec.fill_control.is_some() => {
                let m = self.spec.actuator_model.expect("validated");
                let f = self.spec.fill_control.expect("validated");
                // Where the actuator is, in command terms (as the hold is).
                let from = if i.pressure_output_Pa.is_finite() {
                    i.pressure_output_Pa
                } else {
                    0.0
                } + m.command_offset_Pa;
                self.fill_time_s = m.fill_time_s.unwrap_or_else(|| {
                    lag_fill_time_s(
                        m.time_constant_s,
                        f.pulse_pressure_Pa,
                        from,
                        self.hold_pressure(),
                    )
                });
                self.pulse_done = false;
                self.mode = Mode::Fill { start_s: t };
                self.observer = Some(FirstOrderLag::new(m.time_constant_s, from));
                self.observer_before = from;
                self.observations.push(ShiftObservation {
                    command_s: t,
                    planned_torque_phase_s: t + f.torque_phase_at_s,
                    onset_s: f64::NAN,
                    modelled_pressure_at_onset_Pa: f64::NAN,
                    kiss_belief_Pa: m.kiss_pressure_Pa,
                    fill_time_s: self.fill_time_s,
                    model_predicts_fill: m.fill_time_s.is_none(),
                    torque_phase: CorrectionSums::default(),
                    inertia_phase: CorrectionSums::default(),
                });
            }
            (Mode::Idle | Mode::Fill { .. }, ShiftStage::Torque) => {
                self.start_torque_phase(t, measured, i.pressure_now_Pa);
            }
            (Mode::Idle | Mode::Fill { .. } | Mode::Torque { .. }, ShiftStage::Inertia) => {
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
                    onset_slip: i.slip_rad_s.abs(),
                };
            }
            (
                Mode::Fill { .. } | Mode::Torque { .. } | Mode::Inertia { .. },
                ShiftStage::Locked | ShiftStage::Idle,
            ) => {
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
        // Fill control's own start of the torque phase, at the planned time.
        if let (Mode::Fill { start_s }, Some(f)) = (self.mode, self.spec.fill_control)
            && t - start_s >= f.torque_phase_at_s - 0.5 * self.tick_s
        {
            self.start_torque_phase(t, measured, i.pressure_now_Pa);
        }
        match self.mode {
            Mode::Idle => {}
            Mode::Fill { start_s } => {
                let f = self
                    .spec
                    .fill_control
                    .expect("fill mode needs fill control");
                let hold = self.hold_pressure();
                let dt = self.tick_s;
                let model = self.observer.as_ref().expect("set at the fill's start");
                let u = if self.pulse_done {
                    hold
                } else if model.tau_s() > 0.0
                    && self
                        .spec
                        .actuator_model
                        .is_some_and(|m| m.fill_time_s.is_none())
                {
                    // The lag's exact response over the tick: y' = u + (y − u)·e^(−dt/τ). Pulse
                    // while that stays below the hold; on the tick that would pass it, the command
                    // that lands on it.
                    let a = (-dt / model.tau_s()).exp();
                    let y = model.value();
                    let y_pulse = f.pulse_pressure_Pa + (y - f.pulse_pressure_Pa) * a;
                    if y_pulse < hold {
                        f.pulse_pressure_Pa
                    } else {
                        self.pulse_done = true;
                        ((hold - y * a) / (1.0 - a)).clamp(0.0, f.pulse_pressure_Pa)
                    }
                } else if t - start_s < self.fill_time_s - 0.5 * dt {
                    f.pulse_pressure_Pa
                } else {
                    self.pulse_done = true;
                    hold
                };
                // The model steps with the command at the end of the tick.
                out.pressure_Pa = Some(u);
            }
            Mode::Torque { ramp, p0 } => {
                let reference = ramp.value(t);
                out.reference_Nm = reference;
                let g = self.spec.feedforward.map(|f| f.torque_phase_gain);
                match g.and_then(|g| {
                    let t_c = (reference - self.torque_phase_onset_Nm) / g;
                    let t_c_dot = if t_c >= 0.0 {
                        ramp.slope_per_s / g
                    } else {
                        0.0
                    };
                    self.feedforward(t_c, t_c_dot, i.slip_rad_s)
                }) {
                    Some(u_ff) => {
                        let p = if i.stage == ShiftStage::Torque {
                            let r = ramp.value(t - self.filter_delay_s());
                            let line = self.line_pressure_pa();
                            let p = corrected(&mut self.torque_pid, r, measured, u_ff, line, -1.0);
                            let change = measured - self.torque_phase_onset_Nm;
                            self.observe_correction(false, u_ff, p, i.slip_rad_s, change);
                            p
                        } else {
                            u_ff
                        };
                        out.pressure_Pa = Some(p);
                    }
                    None => {
                        let u = self.torque_pid.update(reference, measured);
                        out.pressure_Pa = Some(p0 - u);
                    }
                }
            }
            Mode::Inertia {
                ramp,
                p0,
                onset_slip,
            } => {
                // The sync floor's lift (none without the floor: the reference as before).
                let lifted = |r: f64| match &self.spec.sync {
                    Some(sync) => {
                        r + sync.reference_lift_Nm(t, ramp.start_s, onset_slip, i.slip_rad_s)
                    }
                    None => r,
                };
                let reference = lifted(ramp.value(t));
                out.reference_Nm = reference;
                let g = self.spec.feedforward.map(|f| f.inertia_phase_gain);
                let moving = ramp.target_reached_at().is_none_or(|t_end| t < t_end);
                match g.and_then(|g| {
                    let t_c_dot = if moving { ramp.slope_per_s / g } else { 0.0 };
                    self.feedforward(reference / g, t_c_dot, i.slip_rad_s)
                }) {
                    Some(u_ff) => {
                        // The slip is not filtered: only the ramp is delayed.
                        let r = lifted(ramp.value(t - self.filter_delay_s()));
                        let line = self.line_pressure_pa();
                        let p = corrected(&mut self.inertia_pid, r, measured, u_ff, line, 1.0);
                        self.observe_correction(true, u_ff, p, i.slip_rad_s, measured);
                        out.pressure_Pa = Some(p);
                    }
                    None => {
                        let u = self.inertia_pid.update(reference, measured);
                        out.pressure_Pa = Some(p0 + u);
                    }
                }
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
        if let (Some(observer), Some(u)) = (self.observer.as_mut(), out.pressure_Pa) {
            self.observer_before = observer.value();
            observer.step(u, self.tick_s);
        }
        self.last = out;
        out
    }

    /// Adds a tick's feedforward `u_ff`, command `u` and measured output torque `output_Nm`
    /// (N·m) at slip `slip` (rad/s) to the current shift's observation (`inertia`: of the
    /// inertia phase, else of the torque phase). Nothing it computes reaches a command.
    fn observe_correction(&mut self, inertia: bool, u_ff: f64, u: f64, slip: f64, output_Nm: f64) {
        let Some(kiss) = self.spec.actuator_model.map(|m| m.kiss_pressure_Pa) else {
            return;
        };
        // The modelled clutch torque: the model's pressure above the kiss belief over the
        // friction law's pressure per N·m at this slip.
        let clutch = match (&self.observer, &self.law) {
            (Some(observer), Some(law)) => {
                let dir = Direction::from_sign(slip);
                let s = slip.is_finite().then(|| slip.abs());
                match (
                    law.command_for_torque(dir, 0.0, s),
                    law.command_for_torque(dir, 1.0, s),
                ) {
                    (Some(p0), Some(p1)) if p1 > p0 => {
                        (observer.value() - kiss).max(0.0) / (p1 - p0)
                    }
                    _ => f64::NAN,
                }
            }
            _ => f64::NAN,
        };
        if let Some(o) = self.observations.last_mut() {
            let sums = if inertia {
                &mut o.inertia_phase
            } else {
                &mut o.torque_phase
            };
            sums.add(u_ff, u, kiss, clutch, output_Nm);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::SyncSpec;

    #[test]
    fn the_sync_floor_lifts_the_reference_only_while_the_slip_lags_its_line() {
        let sync = SyncSpec {
            duration_s: 0.2,
            gain_Nm_per_rad_s: 10.0,
        };
        // Onset at t = 1 s with 100 rad/s: the line is 50 rad/s at 1.1 s and −50 at 1.3 s.
        assert_eq!(sync.reference_lift_Nm(1.1, 1.0, 100.0, 40.0), 0.0);
        assert!((sync.reference_lift_Nm(1.1, 1.0, 100.0, 60.0) - 100.0).abs() < 1e-9);
        // A brake-type element slips negative: the magnitude counts.
        assert!((sync.reference_lift_Nm(1.1, 1.0, 100.0, -60.0) - 100.0).abs() < 1e-9);
        // Past the duration the line runs below zero, so any slip left lifts more and more.
        assert!((sync.reference_lift_Nm(1.3, 1.0, 100.0, 5.0) - 550.0).abs() < 1e-9);
        // Before the onset the line holds the onset slip.
        assert_eq!(sync.reference_lift_Nm(0.9, 1.0, 100.0, 100.0), 0.0);
    }
}
