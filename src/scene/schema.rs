//! The RON scene format: a readable vehicle description. Units are SI unless a field's name says
//! otherwise (`_rpm`, `_kpa`). Every struct rejects unknown fields, so a misspelt field is an error
//! with its line and column, not a silently ignored line.

#![allow(non_snake_case)] // field names carry their units (`_Nm`, `_Pa`)
use crate::plant::Signal;
use serde::{Deserialize, Serialize};

/// A whole scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, bevy_ecs::resource::Resource)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene name: names the default output folder.
    pub name: String,
    /// What the scene is, for people.
    #[serde(default)]
    pub description: String,
    /// Run length, tick and accuracy.
    pub solver: SolverSpec,
    /// Rotating members (shafts, gear-set elements, turbine, wheel).
    pub members: Vec<MemberSpec>,
    /// Translating bodies (the vehicle), speed in m/s.
    #[serde(default)]
    pub bodies: Vec<BodySpec>,
    /// Rigid couplings.
    #[serde(default)]
    pub couplings: Vec<CouplingSpec>,
    /// Input channels and what drives them.
    #[serde(default)]
    pub channels: Vec<ChannelSpec>,
    /// Force elements and friction elements.
    pub parts: Vec<PartSpec>,
    /// Road conditions shared by the tyre and the road load.
    #[serde(default)]
    pub road: RoadSpec,
    /// Gears, shift schedule and shift actuators, if the scene has a transmission.
    #[serde(default)]
    pub transmission: Option<TransmissionSpec>,
    /// Which members and parts the vehicle-level trace columns read.
    #[serde(default)]
    pub sensors: SensorSpec,
    /// Take controller settings from a gain table by the scene's load case.
    #[serde(default)]
    pub gain_schedule: Option<super::schedule::GainScheduleSpec>,
    /// Controllers that plugin crates register by name (e.g. a lock-up slip controller), each
    /// with its own parameters; see [`crate::shift::strategy`].
    #[serde(default)]
    pub controllers: Vec<PluginSpec>,
}

/// A plugin's strategy or controller as a scene names it: the registered name and the plugin's own
/// parameters, kept as raw RON text that the plugin decodes into its own types.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PluginSpec {
    /// Name under which the plugin registered it.
    pub name: String,
    /// The plugin's parameters (any RON value; the plugin decodes and validates them).
    #[serde(default)]
    pub params: Option<Box<ron::value::RawValue>>,
}

/// Run length, control tick and integration accuracy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// Simulated time, s.
    pub duration_s: f64,
    /// Control tick (the ECS schedule period), s.
    #[serde(default = "default_tick")]
    pub tick_s: f64,
    /// Integration method: `Explicit` (Dormand–Prince 5(4), the default) or `Implicit`
    /// (ROS34PW2, for stiff plants such as a tyre's slip at low speed).
    #[serde(default)]
    pub method: crate::integrate::Method,
    /// Relative tolerance of the adaptive integration.
    #[serde(default = "default_tol")]
    pub rtol: f64,
    /// Absolute tolerance of the adaptive integration.
    #[serde(default = "default_tol")]
    pub atol: f64,
    /// Record every this many ticks in the trace.
    #[serde(default = "default_one")]
    pub record_every: usize,
    /// Largest integration step, s. Steps run on across ticks while no system changes an input;
    /// the state at each tick comes from the step's dense output. Below the tick, it caps the
    /// steps within each tick.
    #[serde(default = "default_max_step")]
    pub max_step_s: f64,
    /// A member speed beyond ± this is a runaway and stops the run, rad/s (m/s for a body).
    #[serde(default = "default_max_speed")]
    pub max_speed_rad_s: f64,
    /// Budget of integration steps for the whole run; more stop it (it can never hang).
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
    /// More than this many mode changes within `zeno_window_s` stop the run (Zeno behaviour).
    #[serde(default = "default_zeno_events")]
    pub zeno_events: usize,
    /// Window for `zeno_events`, s.
    #[serde(default = "default_zeno_window")]
    pub zeno_window_s: f64,
    /// Largest relative energy residual (`relative_residual` in summary.json) a run may end
    /// with; beyond it the run fails, its figures not to be trusted.
    #[serde(default = "default_max_energy_residual")]
    pub max_energy_residual: f64,
    /// Largest memory the run's recording may hold, MB (10^6 bytes): the trace and the
    /// shift-quality samples. A run that would need more is an error before it starts.
    #[serde(default = "default_max_memory")]
    pub max_memory_MB: f64,
    /// Write the trace's rows to trace.csv as they are recorded instead of holding them (for a
    /// run whose trace would not fit `max_memory_MB`); the plots draw from every k-th row.
    #[serde(default)]
    pub stream_trace: bool,
}

fn default_max_memory() -> f64 {
    1000.0
}

fn default_max_energy_residual() -> f64 {
    1e-3
}

fn default_max_step() -> f64 {
    0.02
}
fn default_max_speed() -> f64 {
    2000.0
}
fn default_max_steps() -> u64 {
    50_000_000
}
fn default_zeno_events() -> usize {
    100
}
fn default_zeno_window() -> f64 {
    0.01
}

fn default_tick() -> f64 {
    1e-3
}
fn default_tol() -> f64 {
    1e-7
}
fn default_one() -> usize {
    1
}

/// A rotating member.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemberSpec {
    /// Unique name.
    pub name: String,
    /// Moment of inertia, kg·m².
    pub inertia_kgm2: f64,
    /// Initial speed, rad/s.
    #[serde(default)]
    pub speed_rad_s: Option<f64>,
    /// Initial speed, rpm (alternative to `speed_rad_s`).
    #[serde(default)]
    pub speed_rpm: Option<f64>,
}

/// A translating body (the vehicle).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Unique name (shared with the members').
    pub name: String,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Initial speed, m/s.
    #[serde(default)]
    pub speed_m_s: f64,
}

/// A rigid coupling between members.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum CouplingSpec {
    /// Ideal gear: `ω_a = ratio · ω_b`.
    Gear {
        name: String,
        a: String,
        b: String,
        ratio: f64,
    },
    /// Simple planetary set, Willis equation `Z_s·ω_s + Z_r·ω_r = (Z_s + Z_r)·ω_c`.
    Planetary {
        name: String,
        sun: String,
        ring: String,
        carrier: String,
        sun_teeth: f64,
        ring_teeth: f64,
    },
    /// Lever: speeds linear in lever position. The first two entries fix the lever; every further
    /// member is `ω = ω_0 + (ω_1 − ω_0)·(p − p_0)/(p_1 − p_0)`. The name `ground` is the housing.
    Lever {
        name: String,
        members: Vec<(String, f64)>,
    },
    /// A member held to the housing.
    Ground { name: String, member: String },
}

/// An input channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpec {
    /// Unique name with its unit (`clutch2_pressure_Pa`); also the trace column.
    pub name: String,
    /// Signal that drives it from the start; without one it holds `initial` until a system sets it.
    #[serde(default)]
    pub signal: Option<Signal>,
    /// Held value at the start when there is no signal.
    #[serde(default)]
    pub initial: f64,
    /// First-order lag (actuator dynamics), s.
    #[serde(default)]
    pub lag_s: f64,
    /// Lower limit of the value.
    #[serde(
        default = "crate::math::serde_limit::lower::none",
        with = "crate::math::serde_limit::lower"
    )]
    pub min: f64,
    /// Upper limit of the value.
    #[serde(
        default = "crate::math::serde_limit::upper::none",
        with = "crate::math::serde_limit::upper"
    )]
    pub max: f64,
}

/// Road conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadSpec {
    /// Grade β, rad (positive uphill).
    #[serde(default)]
    pub grade_rad: f64,
}

impl Default for RoadSpec {
    fn default() -> Self {
        RoadSpec { grade_rad: 0.0 }
    }
}

/// An idle-speed controller of an engine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdleSpec {
    /// Idle speed, rpm.
    pub speed_rpm: f64,
    /// Throttle per relative speed error.
    #[serde(default = "default_idle_gain")]
    pub gain: f64,
    /// Largest idle throttle.
    #[serde(default = "default_idle_max")]
    pub max_throttle: f64,
}

fn default_idle_gain() -> f64 {
    2.0
}
fn default_idle_max() -> f64 {
    0.2
}

/// A part: a force element or a friction element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PartSpec {
    /// Engine with part-load map (see [`crate::plant::engine::Engine`]).
    Engine {
        name: String,
        member: String,
        throttle: String,
        #[serde(default)]
        spark_cut: Option<String>,
        /// Channel of throttle taken off the driver's throttle by a controller.
        #[serde(default)]
        throttle_reduction: Option<String>,
        /// Full-load brake torque, (rpm, N·m).
        full_load_Nm_vs_rpm: Vec<(f64, f64)>,
        /// Friction torque, (rpm, N·m).
        friction_Nm_vs_rpm: Vec<(f64, f64)>,
        /// Part-load factor per throttle level: (throttle, [(rpm, factor)]).
        part_load: Vec<(f64, Vec<(f64, f64)>)>,
        #[serde(default)]
        dead_time_s: f64,
        #[serde(default)]
        torque_lag_s: f64,
        #[serde(default)]
        initial_throttle: f64,
        #[serde(default = "default_spark_cut")]
        spark_cut_max: f64,
        #[serde(default)]
        idle: Option<IdleSpec>,
    },
    /// Torque converter, eqs 2.1–2.2.
    TorqueConverter {
        name: String,
        pump: String,
        turbine: String,
        /// f_c over speed ratio, rad/s per √(N·m).
        capacity_factor: Vec<(f64, f64)>,
        /// f_t over speed ratio.
        torque_ratio: Vec<(f64, f64)>,
    },
    /// Wet clutch (b given) or brake (b omitted), eqs 3.29–3.30.
    WetClutch {
        name: String,
        a: String,
        #[serde(default)]
        b: Option<String>,
        pressure: String,
        area_radius_faces_m3: f64,
        mu1: f64,
        #[serde(default)]
        mu2_s_per_rad: f64,
        mu_max: f64,
        mu_static: f64,
        #[serde(default)]
        kiss_pressure_Pa: f64,
    },
    /// Clutch with a normalised engagement force (Modelica's `Clutch`).
    Clutch {
        name: String,
        a: String,
        #[serde(default)]
        b: Option<String>,
        engagement: String,
        mu: f64,
        #[serde(default = "default_peak")]
        peak: f64,
        #[serde(default = "default_geo")]
        geometry_m: f64,
        normal_force_max_N: f64,
    },
    /// One-way (sprag) clutch: a drives b, b may overrun.
    OneWayClutch { name: String, a: String, b: String },
    /// Elastic shaft, eq. 3.15; the far end may sit behind a gear of `ratio`.
    ElasticShaft {
        name: String,
        a: String,
        b: String,
        stiffness_Nm_per_rad: f64,
        damping_Nms_per_rad: f64,
        #[serde(default = "default_ratio")]
        ratio: f64,
    },
    /// Linear-slip tyre, eqs 3.17–3.19.
    Tyre {
        name: String,
        wheel: String,
        body: String,
        radius_m: f64,
        slip_slope: f64,
        mu_max: f64,
        #[serde(default = "default_slip_floor")]
        slip_speed_floor_m_s: f64,
    },
    /// Air drag, rolling resistance and grade on a body.
    RoadLoad {
        name: String,
        body: String,
        drag_coefficient: f64,
        frontal_area_m2: f64,
        #[serde(default = "default_air")]
        air_density_kg_m3: f64,
        rolling_resistance: f64,
        #[serde(default = "default_roll_floor")]
        rolling_speed_floor_m_s: f64,
    },
    /// A torque driven by a channel, reacting on the housing or on `reaction`.
    TorqueSource {
        name: String,
        member: String,
        #[serde(default)]
        reaction: Option<String>,
        torque: String,
    },
    /// A speed-dependent load `c0·sat(ω) + c1·ω + c2·ω|ω|`.
    QuadraticLoad {
        name: String,
        member: String,
        #[serde(default)]
        c0_Nm: f64,
        #[serde(default)]
        c1_Nms: f64,
        #[serde(default)]
        c2_Nms2: f64,
        #[serde(default = "default_load_floor")]
        speed_floor_rad_s: f64,
    },
}

fn default_spark_cut() -> f64 {
    0.3
}
fn default_peak() -> f64 {
    1.0
}
fn default_geo() -> f64 {
    1.0
}
fn default_ratio() -> f64 {
    1.0
}
fn default_slip_floor() -> f64 {
    0.1
}
fn default_air() -> f64 {
    1.2
}
fn default_roll_floor() -> f64 {
    0.01
}
fn default_load_floor() -> f64 {
    0.1
}

impl PartSpec {
    /// The part's name.
    pub fn name(&self) -> &str {
        match self {
            PartSpec::Engine { name, .. }
            | PartSpec::TorqueConverter { name, .. }
            | PartSpec::WetClutch { name, .. }
            | PartSpec::Clutch { name, .. }
            | PartSpec::OneWayClutch { name, .. }
            | PartSpec::ElasticShaft { name, .. }
            | PartSpec::Tyre { name, .. }
            | PartSpec::RoadLoad { name, .. }
            | PartSpec::TorqueSource { name, .. }
            | PartSpec::QuadraticLoad { name, .. } => name,
        }
    }

    /// The part's kind as written in the scene.
    pub fn kind(&self) -> &'static str {
        match self {
            PartSpec::Engine { .. } => "Engine",
            PartSpec::TorqueConverter { .. } => "TorqueConverter",
            PartSpec::WetClutch { .. } => "WetClutch",
            PartSpec::Clutch { .. } => "Clutch",
            PartSpec::OneWayClutch { .. } => "OneWayClutch",
            PartSpec::ElasticShaft { .. } => "ElasticShaft",
            PartSpec::Tyre { .. } => "Tyre",
            PartSpec::RoadLoad { .. } => "RoadLoad",
            PartSpec::TorqueSource { .. } => "TorqueSource",
            PartSpec::QuadraticLoad { .. } => "QuadraticLoad",
        }
    }
}

/// Gears, shift schedule and shift actuators.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransmissionSpec {
    /// Member whose speed the shift schedule reads (the output shaft).
    pub output: String,
    /// Channel whose value the shift schedule reads as throttle.
    pub throttle: String,
    /// Gear the run starts in.
    pub initial_gear: String,
    /// Gears: names and applied elements.
    pub gears: Vec<GearSpec>,
    /// Shifts.
    pub shifts: Vec<ShiftSpec>,
}

/// A gear: its name (used as the phase name while in it) and its applied elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearSpec {
    /// Name (`first`, `second`, ...).
    pub name: String,
    /// Friction elements applied in this gear.
    pub applied: Vec<String>,
}

/// A shift between two gears.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftSpec {
    /// Gear shifted from.
    pub from: String,
    /// Gear shifted to.
    pub to: String,
    /// Element that hands over (a one-way clutch overruns by itself).
    pub off_going: String,
    /// Element that takes over.
    pub on_coming: String,
    /// Up: commanded when the output speed rises to the schedule line; down: when it falls to it.
    #[serde(default)]
    pub direction: ShiftDirection,
    /// Output speed at which the shift is commanded, (throttle, rpm).
    pub schedule_rpm_vs_throttle: Vec<(f64, f64)>,
    /// How the on-coming element is applied.
    pub actuator: ActuatorSpec,
}

/// Which way a shift goes, and so which side of its schedule line commands it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ShiftDirection {
    /// Commanded when the output speed reaches the line from below.
    #[default]
    Up,
    /// Commanded when the output speed falls to the line (or the throttle raises the line above
    /// it: a kick-down).
    Down,
}

/// How a shift drives its clutches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ActuatorSpec {
    /// Open loop: at the command, `channel` follows `profile` (time since the command); e.g. a
    /// fill delay then eq. 3.46: `Rise(delay_s: 0.1, p0: 650000, tau_s: 0.3)`.
    OpenLoop { channel: String, profile: Signal },
    /// Closed loop on the output-shaft torque sensor (thesis ch. 4.3): fill profile, then
    /// per-phase pressure PIDs against reference ramps and engine torque reduction.
    TorqueSensor(Box<crate::control::UpshiftControlSpec>),
    /// Open loop on several channels at once, each following its profile (time since the
    /// command): the off-going clutch's release and the on-coming clutch's apply of a
    /// clutch-to-clutch shift, with their overlap.
    Profiles(Vec<(String, Signal)>),
    /// A shift strategy registered by a plugin crate under `name` (see
    /// [`crate::shift::strategy`]); the core never names it.
    Strategy(PluginSpec),
}

impl ActuatorSpec {
    /// The channels the actuator drives and the profiles it starts at the shift command (none for
    /// a plugin's strategy, which drives its channels itself).
    pub fn command_profiles(&self) -> Vec<(&str, &Signal)> {
        match self {
            ActuatorSpec::OpenLoop { channel, profile } => vec![(channel, profile)],
            ActuatorSpec::TorqueSensor(spec) => vec![(&spec.channel, &spec.fill)],
            ActuatorSpec::Profiles(p) => p.iter().map(|(c, s)| (c.as_str(), s)).collect(),
            ActuatorSpec::Strategy(_) => Vec::new(),
        }
    }
}

/// Which parts the vehicle-level trace columns come from.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Engine member (`engine_speed_rpm`).
    #[serde(default)]
    pub engine: Option<String>,
    /// Turbine member (`turbine_speed_rpm`).
    #[serde(default)]
    pub turbine: Option<String>,
    /// Output-shaft member (`output_speed_rpm`).
    #[serde(default)]
    pub output: Option<String>,
    /// Part whose `<name>_torque_Nm` output is the output-shaft torque (`output_torque_Nm`).
    #[serde(default)]
    pub output_torque: Option<String>,
    /// Vehicle body (`vehicle_speed_m_s`, `accel_m_s2`, `jerk_m_s3`).
    #[serde(default)]
    pub vehicle: Option<String>,
}
