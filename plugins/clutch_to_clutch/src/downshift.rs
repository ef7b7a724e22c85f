//! Power-on downshift with engine-speed matching (4-2 kick-down to 2nd-prime, 3-2, and 2-1 where
//! the one-way clutch takes over again).
//!
//! Under power the off-going clutch is released first and the engine and turbine run up on their
//! own torque; the on-coming element must take over just when the turbine reaches its new-gear
//! speed `ω_target = i_to · ω_output` (i_to computed by the network from the chart). Stages, in
//! [`shiftlab::shift::ShiftStage`] terms release = fill, run-up = inertia phase, apply = torque
//! phase:
//! - **release**: the off-going pressure falls at `release_Pa_per_s` until the clutch slips;
//!   the on-coming piston is pre-filled to `prefill_Pa` (below its kiss point: no torque yet);
//! - **run-up**: the off-going pressure follows a PI law that keeps the turbine on a straight
//!   speed reference from its speed at break-loose to `ω_target` in `run_up_s`, so it arrives
//!   without overshoot (flare past the target);
//! - **apply**: when the turbine is within `sync_window_rad_s` of `ω_target`, the off-going clutch
//!   is released and the on-coming pressure steps to `apply_pressure_Pa` and ramps to
//!   `lock_pressure_Pa`; a one-way clutch on-coming needs no pressure, it locks at sync itself.

use crate::common::{Entities, ShiftParts, turbine};
use bevy_ecs::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use shiftlab::control::pid::{AntiWindup, Pid, PidConfig};
use shiftlab::plant::ChannelId;
use shiftlab::record::{Column, Recording};
use shiftlab::scene::SceneError;
use shiftlab::shift::{Attach, Control, ResolveCtx, ShiftStage, ShiftState, SpawnCtx};
use shiftlab::sim::{ChannelCommand, Clock, PlantReadings, Readout, TickSet};

/// The strategy `PowerOnDownshift(...)` on a shift, with its parameters as a scene writes them.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "PowerOnDownshift", deny_unknown_fields)]
pub struct PowerOnDownshift {
    /// Input (turbine) member.
    #[serde(default = "turbine")]
    pub input: String,
    /// Off-going pressure fall until it slips, Pa/s.
    pub release_Pa_per_s: f64,
    /// On-coming pre-fill pressure (below kiss), Pa.
    pub prefill_Pa: f64,
    /// Run-up time aimed at, s.
    pub run_up_s: f64,
    /// Proportional gain of the off-going pressure on the turbine speed error, Pa per rad/s.
    pub kp_Pa_per_rad_s: f64,
    /// Integral gain, Pa per rad.
    pub ki_Pa_per_rad: f64,
    /// Turbine speed error to the target at which the on-coming element is applied, rad/s.
    pub sync_window_rad_s: f64,
    /// On-coming pressure at apply, Pa.
    pub apply_pressure_Pa: f64,
    /// On-coming pressure ramp after apply, Pa/s.
    pub ramp_Pa_per_s: f64,
    /// Holding pressure, Pa.
    pub lock_pressure_Pa: f64,
}

/// What the controller measured over its shift.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DownshiftLog {
    /// Command time, s.
    pub commanded_s: Option<f64>,
    /// When the on-coming element was applied, s.
    pub applied_s: Option<f64>,
    /// Turbine speed minus its target when the on-coming element was applied, rad/s.
    pub mismatch_at_apply_rad_s: Option<f64>,
    /// When the on-coming element locked, s.
    pub locked_s: Option<f64>,
    /// Slip speed of the on-coming element just before it locked, rad/s.
    pub slip_before_lock_rad_s: f64,
    /// Largest rise of the turbine above its target (flare), rad/s.
    pub max_overshoot_rad_s: f64,
}

/// The controller of one downshift, on the shift's entity.
#[derive(Component, Debug, Clone)]
pub struct Downshift {
    params: PowerOnDownshift,
    at: Entities,
    on_channel: Option<ChannelId>,
    off_channel: ChannelId,
    ratio_to: f64,
    /// Where the downshift is: the release of the off-going clutch is its fill, the run-up on
    /// the off-going clutch's slip its inertia phase, the apply at sync its torque phase.
    stage: ShiftStage,
    p_on: f64,
    p_off: f64,
    p_slip: f64,
    w0: f64,
    t0: f64,
    /// The run-up's PI on the turbine speed (no limits: the pressure is clamped after the slip
    /// pressure is added).
    speed_pi: Pid,
    /// The on-coming (if it has a channel) and off-going pressure commands.
    columns: (Option<Column>, Column),
    /// What happened.
    pub log: DownshiftLog,
}

struct Resolved {
    params: PowerOnDownshift,
    parts: ShiftParts,
    off_channel: ChannelId,
    ratio_to: f64,
    /// The on-coming and off-going elements' names (for their columns).
    names: [String; 2],
}

impl Control for PowerOnDownshift {
    const KIND: &'static str = "PowerOnDownshift";

    fn resolve(&self, ctx: &ResolveCtx<'_>) -> Result<Box<dyn Attach>, SceneError> {
        let parts = ShiftParts::resolve(ctx, "input", &self.input)?;
        let Some(off_channel) = parts.off.channel else {
            return Err(ctx
                .err_here("PowerOnDownshift needs an off-going clutch applied through a channel"));
        };
        let ratio_to = parts.ratio(ctx, "input", true)?;
        let names = [parts.on.id, parts.off.id].map(|id| ctx.friction_name(id).to_string());
        Ok(Box::new(Resolved {
            params: self.clone(),
            parts,
            off_channel,
            ratio_to,
            names,
        }))
    }

    fn add_systems(schedule: &mut Schedule) {
        schedule.add_systems(control_downshifts.in_set(TickSet::Control));
    }
}

impl Attach for Resolved {
    fn spawn(self: Box<Self>, ctx: &mut SpawnCtx<'_>) {
        let r = *self;
        let at = Entities::of(&r.parts, ctx);
        let [on, off] = r.names.clone();
        let column =
            |ctx: &mut SpawnCtx<'_>, n: &str| ctx.column(format!("{n}_pressure_command_Pa"));
        let columns = (
            r.parts.on.channel.map(|_| column(ctx, &on)),
            column(ctx, &off),
        );
        let mut pi = PidConfig::proportional(r.params.kp_Pa_per_rad_s);
        pi.ki = r.params.ki_Pa_per_rad;
        pi.anti_windup = AntiWindup::None;
        ctx.insert(Downshift {
            at,
            on_channel: r.parts.on.channel,
            off_channel: r.off_channel,
            ratio_to: r.ratio_to,
            stage: ShiftStage::Idle,
            p_on: 0.0,
            p_off: 0.0,
            p_slip: 0.0,
            w0: 0.0,
            t0: 0.0,
            speed_pi: Pid::new(pi, ctx.tick_s()),
            columns,
            log: DownshiftLog::default(),
            params: r.params,
        });
    }
}

/// One control tick of every power-on downshift.
#[allow(clippy::too_many_arguments)]
pub fn control_downshifts(
    clock: Res<Clock>,
    state: Res<ShiftState>,
    mut shifts: Query<(Entity, &mut Downshift)>,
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
        let w_input = speed(c.at.input);
        let target = c.ratio_to * speed(c.at.output);
        let error = w_input - target;
        let slip_on = on.slip_rad_s;
        let off_locked = off.locked();
        let on_locked = on.locked();
        let pr = c.params.clone();
        if c.stage == ShiftStage::Idle {
            c.stage = ShiftStage::Fill;
            c.t0 = t;
            c.log = DownshiftLog {
                commanded_s: Some(t),
                ..Default::default()
            };
            c.p_off = readings.commands[c.off_channel.0];
            c.p_on = pr.prefill_Pa;
            c.speed_pi = Pid::new(*c.speed_pi.config(), dt);
        }
        if matches!(
            c.stage,
            ShiftStage::Fill | ShiftStage::Inertia | ShiftStage::Torque
        ) {
            c.log.max_overshoot_rad_s = c.log.max_overshoot_rad_s.max(error);
            if !on_locked {
                c.log.slip_before_lock_rad_s = slip_on;
            }
        }
        match c.stage {
            ShiftStage::Idle => {}
            ShiftStage::Fill => {
                c.p_off = (c.p_off - pr.release_Pa_per_s * dt).max(0.0);
                if !off_locked {
                    c.stage = ShiftStage::Inertia;
                    c.p_slip = c.p_off;
                    c.w0 = w_input;
                    c.t0 = t;
                }
            }
            ShiftStage::Inertia => {
                let frac = ((t - c.t0) / pr.run_up_s).min(1.0);
                let reference = c.w0 + (target - c.w0) * frac;
                let e = w_input - reference;
                c.p_off = (c.p_slip + c.speed_pi.update(e, 0.0)).clamp(0.0, pr.lock_pressure_Pa);
                if error > -pr.sync_window_rad_s {
                    c.stage = ShiftStage::Torque;
                    c.log.applied_s = Some(t);
                    c.log.mismatch_at_apply_rad_s = Some(error);
                    c.p_on = pr.apply_pressure_Pa;
                    c.p_off = 0.0;
                }
            }
            ShiftStage::Torque | ShiftStage::Locked => {
                c.p_off = 0.0;
                c.p_on = (c.p_on + pr.ramp_Pa_per_s * dt).min(pr.lock_pressure_Pa);
                if c.stage == ShiftStage::Torque && on_locked {
                    c.stage = ShiftStage::Locked;
                    c.log.locked_s = Some(t);
                }
                if c.stage == ShiftStage::Locked && !mine && c.p_on >= pr.lock_pressure_Pa {
                    c.stage = ShiftStage::Idle;
                }
            }
        }
        if let (Some(ch), Some(column)) = (c.on_channel, c.columns.0) {
            recording.set(column, c.p_on);
            commands.write(ChannelCommand::hold(ch, c.p_on));
        }
        recording.set(c.columns.1, c.p_off);
        commands.write(ChannelCommand::hold(c.off_channel, c.p_off));
    }
}
