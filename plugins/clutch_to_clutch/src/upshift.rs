//! Clutch-to-clutch upshift (2-3, 3-4, 4-5 of the 545RFE) with a closed loop on the off-going
//! clutch's torque sensor and on the on-coming clutch's slip.
//!
//! Stages, each decided from what a TCU measures (no plant events):
//! - **fill** (`fill_s`): the on-coming piston fills to `fill_pressure_Pa`; the off-going clutch
//!   keeps its pressure.
//! - **torque phase**: the on-coming pressure ramps up at `ramp_Pa_per_s`; the off-going pressure
//!   follows the torque the off-going clutch still carries, `P = P_kiss + margin·|T_off|/(AR·μ_s)`
//!   (eq. 3.29 solved for P), so its capacity stays just above its load and it lets go neither
//!   early (flare) nor late (tie-up). The torque phase ends when the off-going torque, with the
//!   sign it had in the old gear, falls to `handover_Nm` (or reverses: a beginning tie-up), or when
//!   the off-going clutch starts to slip: it is then released at once.
//! - **inertia phase**: the on-coming pressure follows a PI law on the on-coming slip against a
//!   straight reference from its slip at hand-over to zero in `inertia_time_s`, plus
//!   `flare_gain_Pa_per_rad_s` per rad/s the turbine runs above its old-gear speed.
//! - **locked**: the on-coming clutch locked; its pressure ramps to `lock_pressure_Pa`.

use crate::common::{Element, Entities, ShiftParts, turbine};
use bevy_ecs::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use shiftlab::control::pid::{AntiWindup, Pid, PidConfig};
use shiftlab::plant::Direction;
use shiftlab::record::{Column, Recording};
use shiftlab::scene::SceneError;
use shiftlab::shift::{Attach, Control, ResolveCtx, ShiftStage, ShiftState, SpawnCtx};
use shiftlab::sim::{ChannelCommand, Clock, PlantReadings, Readout, TickSet};

/// The strategy `ClutchToClutch(...)` on a shift, with its parameters as a scene writes them.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "ClutchToClutch", deny_unknown_fields)]
pub struct ClutchToClutch {
    /// Input (turbine) member.
    #[serde(default = "turbine")]
    pub input: String,
    /// Fill time, s.
    pub fill_s: f64,
    /// Fill pressure of the on-coming clutch, Pa.
    pub fill_pressure_Pa: f64,
    /// On-coming pressure ramp in the torque phase, Pa/s.
    pub ramp_Pa_per_s: f64,
    /// Off-going capacity over the torque it carries (> 1).
    pub margin: f64,
    /// Off-going torque at which the torque phase ends, N·m.
    pub handover_Nm: f64,
    /// Inertia-phase duration aimed at, s.
    pub inertia_time_s: f64,
    /// Proportional gain on the slip error, Pa per rad/s.
    pub kp_Pa_per_rad_s: f64,
    /// Integral gain on the slip error, Pa per rad.
    pub ki_Pa_per_rad: f64,
    /// Extra on-coming pressure per rad/s of turbine flare, Pa per rad/s.
    pub flare_gain_Pa_per_rad_s: f64,
    /// Holding pressure once locked, Pa.
    pub lock_pressure_Pa: f64,
}

/// What the controller measured over its shift.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UpshiftLog {
    /// Command time, s.
    pub commanded_s: Option<f64>,
    /// When the controller ended the torque phase, s.
    pub handover_s: Option<f64>,
    /// When the on-coming clutch locked, s.
    pub locked_s: Option<f64>,
    /// Largest rise of the turbine above its old-gear speed (flare), rad/s.
    pub max_flare_rad_s: f64,
    /// Largest off-going torque against its old-gear sign (tie-up), N·m.
    pub max_tieup_nm: f64,
}

/// The controller of one shift, on the shift's entity.
#[derive(Component, Debug, Clone)]
pub struct C2cUpshift {
    params: ClutchToClutch,
    off: Element,
    at: Entities,
    on_channel: shiftlab::plant::ChannelId,
    off_channel: shiftlab::plant::ChannelId,
    /// The on-coming element's kiss point (the law's command for no capacity), Pa.
    on_kiss: f64,
    ratio_from: f64,
    /// The stage as the controller decides it from what it measures.
    stage: ShiftStage,
    sign_off: f64,
    p_on: f64,
    p_off: f64,
    p_hold: f64,
    slip0: f64,
    t0: f64,
    /// The inertia phase's PI on the on-coming slip (no output limits: the pressure is clamped
    /// after the hold pressure and the flare term are added).
    slip_pi: Pid,
    /// The on-coming and off-going pressure commands.
    columns: [Column; 2],
    /// What happened.
    pub log: UpshiftLog,
}

struct Resolved {
    params: ClutchToClutch,
    parts: ShiftParts,
    on_channel: shiftlab::plant::ChannelId,
    off_channel: shiftlab::plant::ChannelId,
    on_kiss: f64,
    ratio_from: f64,
    /// The on-coming and off-going elements' names (for their columns).
    names: [String; 2],
}

impl Control for ClutchToClutch {
    const KIND: &'static str = "ClutchToClutch";

    fn resolve(&self, ctx: &ResolveCtx<'_>) -> Result<Box<dyn Attach>, SceneError> {
        let parts = ShiftParts::resolve(ctx, "input", &self.input)?;
        let (Some(on_channel), Some(off_channel)) = (parts.on.channel, parts.off.channel) else {
            return Err(ctx.err_here(
                "ClutchToClutch needs clutches applied through a channel on both sides (not a \
                 one-way clutch)",
            ));
        };
        let kiss = |e: &Element| e.command_for_capacity(Direction::Forward, 0.0);
        let (Some(on_kiss), Some(_)) = (kiss(&parts.on), kiss(&parts.off)) else {
            return Err(ctx.err_here(
                "ClutchToClutch needs laws that give the command for a wanted capacity",
            ));
        };
        let ratio_from = parts.ratio(ctx, "input", false)?;
        let names = [parts.on.id, parts.off.id].map(|id| ctx.friction_name(id).to_string());
        Ok(Box::new(Resolved {
            params: self.clone(),
            parts,
            on_channel,
            off_channel,
            on_kiss,
            ratio_from,
            names,
        }))
    }

    fn add_systems(schedule: &mut Schedule) {
        schedule.add_systems(control_upshifts.in_set(TickSet::Control));
    }
}

impl Attach for Resolved {
    fn spawn(self: Box<Self>, ctx: &mut SpawnCtx<'_>) {
        let r = *self;
        let at = Entities::of(&r.parts, ctx);
        let columns = r
            .names
            .clone()
            .map(|n| ctx.column(format!("{n}_pressure_command_Pa")));
        let mut pi = PidConfig::proportional(r.params.kp_Pa_per_rad_s);
        pi.ki = r.params.ki_Pa_per_rad;
        pi.anti_windup = AntiWindup::None;
        let control = C2cUpshift {
            off: r.parts.off.clone(),
            at,
            on_channel: r.on_channel,
            off_channel: r.off_channel,
            on_kiss: r.on_kiss,
            ratio_from: r.ratio_from,
            stage: ShiftStage::Idle,
            sign_off: 1.0,
            p_on: 0.0,
            p_off: 0.0,
            p_hold: 0.0,
            slip0: 0.0,
            t0: 0.0,
            slip_pi: Pid::new(pi, ctx.tick_s()),
            columns,
            log: UpshiftLog::default(),
            params: r.params,
        };
        ctx.insert(control);
    }
}

/// One control tick of every clutch-to-clutch upshift.
#[allow(clippy::too_many_arguments)]
pub fn control_upshifts(
    clock: Res<Clock>,
    state: Res<ShiftState>,
    mut shifts: Query<(Entity, &mut C2cUpshift)>,
    readouts: Query<&Readout>,
    readings: Res<PlantReadings>,
    mut recording: ResMut<Recording>,
    mut commands: MessageWriter<ChannelCommand>,
) {
    let t = clock.now();
    let dt = clock.tick_s;
    for (entity, mut c) in &mut shifts {
        let mine = state.stage_of(entity) != ShiftStage::Idle;
        if c.stage == ShiftStage::Idle && !mine {
            continue;
        }
        let c = &mut *c;
        let friction = |e: Entity| readouts.get(e).ok().and_then(Readout::friction);
        let (Some(on), Some(off)) = (friction(c.at.on), friction(c.at.off)) else {
            continue;
        };
        let speed = |e: Entity| {
            readouts
                .get(e)
                .ok()
                .and_then(Readout::member)
                .map_or(f64::NAN, |m| m.speed)
        };
        let t_off = off.torque_Nm;
        let flare = speed(c.at.input) - c.ratio_from * speed(c.at.output);
        let slip_on = on.slip_rad_s;
        let slip_off = off.slip_rad_s;
        let off_locked = off.locked();
        let on_locked = on.locked();
        let pr = c.params.clone();
        if c.stage == ShiftStage::Idle {
            c.stage = ShiftStage::Fill;
            c.t0 = t;
            c.log = UpshiftLog {
                commanded_s: Some(t),
                ..Default::default()
            };
            c.sign_off = if t_off >= 0.0 { 1.0 } else { -1.0 };
            c.p_off = readings.commands[c.off_channel.0];
            c.slip_pi = Pid::new(*c.slip_pi.config(), dt);
        }
        if matches!(
            c.stage,
            ShiftStage::Fill | ShiftStage::Torque | ShiftStage::Inertia
        ) {
            c.log.max_flare_rad_s = c.log.max_flare_rad_s.max(flare);
            if off_locked {
                c.log.max_tieup_nm = c.log.max_tieup_nm.max(-c.sign_off * t_off);
            }
        }
        match c.stage {
            ShiftStage::Idle => {}
            ShiftStage::Fill => {
                c.p_on = pr.fill_pressure_Pa;
                if t - c.t0 >= pr.fill_s - 1e-12 {
                    c.stage = ShiftStage::Torque;
                }
            }
            ShiftStage::Torque => {
                c.p_on += pr.ramp_Pa_per_s * dt;
                // Eq. 3.29 solved for the pressure: the capacity stays `margin` above the load.
                let need = c
                    .off
                    .command_for_capacity(Direction::from_sign(t_off), pr.margin * t_off.abs())
                    .unwrap_or(c.p_off);
                c.p_off = c.p_off.min(need);
                let carried = c.sign_off * t_off;
                if carried <= pr.handover_Nm || !off_locked || slip_off.abs() > 0.5 {
                    c.stage = ShiftStage::Inertia;
                    c.log.handover_s = Some(t);
                    c.p_off = 0.0;
                    c.p_hold = c.p_on;
                    c.slip0 = slip_on;
                    c.t0 = t;
                }
            }
            ShiftStage::Inertia => {
                c.p_off = 0.0;
                let frac = ((t - c.t0) / pr.inertia_time_s).min(1.0);
                let reference = c.slip0 * (1.0 - frac);
                let e = (slip_on - reference) * c.slip0.signum();
                c.p_on = c.p_hold
                    + c.slip_pi.update(e, 0.0)
                    + pr.flare_gain_Pa_per_rad_s * flare.max(0.0);
                c.p_on = c.p_on.clamp(c.on_kiss, pr.lock_pressure_Pa);
                if on_locked {
                    c.stage = ShiftStage::Locked;
                    c.log.locked_s = Some(t);
                }
            }
            ShiftStage::Locked => {
                c.p_off = 0.0;
                c.p_on = (c.p_on + pr.ramp_Pa_per_s * dt).min(pr.lock_pressure_Pa);
                if !mine && c.p_on >= pr.lock_pressure_Pa {
                    c.stage = ShiftStage::Idle;
                }
            }
        }
        recording.set(c.columns[0], c.p_on);
        recording.set(c.columns[1], c.p_off);
        commands.write(ChannelCommand::hold(c.on_channel, c.p_on));
        commands.write(ChannelCommand::hold(c.off_channel, c.p_off));
    }
}
