//! A shiftlab plugin crate: slip control of the torque converter's lock-up clutch (scenes list
//! `LockupSlipControl(...)` in their `controllers`). The 45RFE applies its lock-up clutch only in
//! 2nd–4th above about 22 mph (parameter sheet, S); outside that window, and during every shift,
//! the clutch is released and the converter works open.
//!
//! While enabled, the lock-up pressure follows a PI law (the core's [`Pid`]) on the converter
//! slip `s = ω_pump − ω_turbine` against `slip_target_rad_s`, added to the clutch's kiss point
//! (its law's inverse at zero torque): too much slip raises the pressure (more clutch torque,
//! eq. 3.29), too little lowers it. A small controlled slip (tens of rpm) damps the driveline
//! while recovering most of the converter loss. The trace gets `<clutch>_lockup_enabled`,
//! `<clutch>_slip_target_rad_s` and `<clutch>_pressure_command_Pa` beside the clutch's own
//! `<clutch>_slip_rad_s`.

use bevy_ecs::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use shiftlab::control::pid::{AntiWindup, Pid, PidConfig};
use shiftlab::plant::{ChannelId, Direction};
use shiftlab::record::{Column, Recording};
use shiftlab::scene::SceneError;
use shiftlab::scene::error::Step;
use shiftlab::shift::{Attach, Control, GearId, Phase, ResolveCtx, ShiftState, SpawnCtx};
use shiftlab::sim::{ChannelCommand, Clock, Readout, TickSet};

/// The controller `LockupSlipControl(...)` in a scene's `controllers`, with its parameters as the
/// scene writes them.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "LockupSlipControl", deny_unknown_fields)]
pub struct LockupSlipControl {
    /// The lock-up clutch (a clutch between pump and turbine, applied through a channel).
    pub clutch: String,
    /// Gears in which lock-up is allowed.
    pub gears: Vec<String>,
    /// Lowest output-shaft speed for lock-up, rpm.
    pub min_output_rpm: f64,
    /// Slip speed aimed at, rad/s.
    pub slip_target_rad_s: f64,
    /// Proportional gain, Pa per rad/s of slip error.
    pub kp_Pa_per_rad_s: f64,
    /// Integral gain, Pa per rad.
    pub ki_Pa_per_rad: f64,
    /// Highest lock-up pressure, Pa.
    pub max_pressure_Pa: f64,
    /// Time after a gear is reached before lock-up begins, s.
    #[serde(default = "settle")]
    pub settle_s: f64,
}

fn settle() -> f64 {
    0.3
}

/// The controller, on its own entity.
#[derive(Component, Debug, Clone)]
pub struct Lockup {
    params: LockupSlipControl,
    gears: Vec<GearId>,
    channel: ChannelId,
    clutch: Entity,
    output: Entity,
    /// The clutch's kiss point: the law's command for no capacity, Pa.
    kiss_pa: f64,
    /// PI on the slip error, its output the pressure above the kiss point.
    slip_pi: Pid,
    enabled: bool,
    /// `<controller>_enabled` (1 while lock-up is on), the slip target and the pressure command.
    columns: [Column; 3],
}

struct Resolved {
    params: LockupSlipControl,
    gears: Vec<GearId>,
    clutch: shiftlab::network::FrictionId,
    channel: ChannelId,
    output: shiftlab::network::MemberId,
    kiss_pa: f64,
    name: String,
}

impl Control for LockupSlipControl {
    const KIND: &'static str = "LockupSlipControl";

    fn resolve(&self, ctx: &ResolveCtx<'_>) -> Result<Box<dyn Attach>, SceneError> {
        ctx.scene_controller()?;
        let clutch = ctx.friction("clutch", &self.clutch)?;
        let law = ctx.law(clutch);
        let (Some(channel), Some(kiss_pa)) = (
            law.channel(),
            law.command_for_torque(Direction::Forward, 0.0, None),
        ) else {
            return Err(ctx.err(
                "clutch",
                format!(
                    "`{}` is not applied through a channel with an invertible law (a wet clutch)",
                    self.clutch
                ),
            ));
        };
        let gears = self
            .gears
            .iter()
            .enumerate()
            .map(|(k, g)| {
                ctx.gear("gears", g).map_err(|mut e| {
                    let at = ctx.err_in(&[Step::Field("gears"), Step::Index(k)], "gears", "");
                    (e.line, e.column) = (at.line, at.column);
                    e
                })
            })
            .collect::<Result<_, _>>()?;
        for (field, v) in [
            ("kp_Pa_per_rad_s", self.kp_Pa_per_rad_s),
            ("ki_Pa_per_rad", self.ki_Pa_per_rad),
            ("max_pressure_Pa", self.max_pressure_Pa),
        ] {
            if !v.is_finite() {
                return Err(ctx.err(field, format!("expected a finite number, got {v}")));
            }
        }
        Ok(Box::new(Resolved {
            params: self.clone(),
            gears,
            clutch,
            channel,
            output: ctx.transmission()?.output,
            kiss_pa,
            name: ctx.friction_name(clutch).to_string(),
        }))
    }

    fn add_systems(schedule: &mut Schedule) {
        schedule.add_systems(control_lockup.in_set(TickSet::Control));
    }
}

impl Attach for Resolved {
    fn spawn(self: Box<Self>, ctx: &mut SpawnCtx<'_>) {
        let r = *self;
        let columns = [
            ctx.column(format!("{}_lockup_enabled", r.name)),
            ctx.column(format!("{}_slip_target_rad_s", r.name)),
            ctx.column(format!("{}_pressure_command_Pa", r.name)),
        ];
        let mut pi = PidConfig::proportional(r.params.kp_Pa_per_rad_s);
        pi.ki = r.params.ki_Pa_per_rad;
        // The pressure is the kiss point plus the PI's output, within 0..max_pressure_Pa; no
        // integration into the limits.
        pi.u_min = -r.kiss_pa;
        pi.u_max = r.params.max_pressure_Pa - r.kiss_pa;
        pi.anti_windup = AntiWindup::ConditionalIntegration;
        let control = Lockup {
            gears: r.gears,
            channel: r.channel,
            clutch: ctx.read_friction(r.clutch),
            output: ctx.read_member(r.output),
            kiss_pa: r.kiss_pa,
            slip_pi: Pid::new(pi, ctx.tick_s()),
            enabled: false,
            columns,
            params: r.params,
        };
        ctx.insert(control);
    }
}

/// One control tick of the lock-up controller.
pub fn control_lockup(
    clock: Res<Clock>,
    state: Res<ShiftState>,
    mut q: Query<&mut Lockup>,
    readouts: Query<&Readout>,
    mut recording: ResMut<Recording>,
    mut commands: MessageWriter<ChannelCommand>,
) {
    const RPM: f64 = std::f64::consts::PI / 30.0;
    let t = clock.now();
    for mut c in &mut q {
        let c = &mut *c;
        let read = |e: Entity| readouts.get(e).ok();
        let slip = read(c.clutch)
            .and_then(Readout::friction)
            .map_or(f64::NAN, |r| r.slip_rad_s);
        let output_speed = read(c.output)
            .and_then(Readout::member)
            .map_or(f64::NAN, |r| r.speed);
        let enabled = match &state.phase {
            Phase::Gear(_) => {
                c.gears.contains(&state.gear)
                    && t - state.phase_start_s >= c.params.settle_s
                    && output_speed >= c.params.min_output_rpm * RPM
            }
            Phase::Shifting(_) => false,
        };
        let pressure = if enabled {
            if !c.enabled {
                c.slip_pi = Pid::new(*c.slip_pi.config(), clock.tick_s);
            }
            c.kiss_pa + c.slip_pi.update(slip, c.params.slip_target_rad_s)
        } else {
            0.0
        };
        c.enabled = enabled;
        recording.set(c.columns[0], if enabled { 1.0 } else { 0.0 });
        recording.set(c.columns[1], c.params.slip_target_rad_s);
        recording.set(c.columns[2], pressure);
        commands.write(ChannelCommand::hold(c.channel, pressure));
    }
}

/// The plugin: the lock-up slip controller.
pub struct LockupPlugin;

impl shiftlab::Plugin for LockupPlugin {
    fn build(&self, app: &mut shiftlab::App) {
        app.add_controller::<LockupSlipControl>();
    }

    fn name(&self) -> &'static str {
        "lockup"
    }
}
