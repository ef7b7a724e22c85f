//! Shift quality of every shift of a run, measured the same way for open- and closed-loop runs:
//! duration, jerk integral (eq. 4.1) and clutch energy (eq. 4.2, on-coming and off-going) per
//! phase, flare (turbine above its old-gear speed in an upshift, above its new-gear speed in a
//! downshift), tie-up (off-going clutch still locked while carrying torque against its old-gear
//! sign), speed mismatch when the on-coming element starts to carry torque, and the energy
//! residual over the shift.

use crate::common::turbine;
use bevy_ecs::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use shiftlab::network::FrictionId;
use shiftlab::output::{Report, RunView, SummarySection};
use shiftlab::scene::kinds::Tagged;
use shiftlab::scene::{Loaded, Scene, SceneError};
use shiftlab::shift::{
    Attach, Control, PartEntities, ResolveCtx, ShiftDirection, ShiftPlan, ShiftState, SpawnCtx,
};
use shiftlab::sim::{PlantReadings, Readout, RunResult, Simulation, TickSet};
use std::path::{Path, PathBuf};

/// One phase of one shift.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseQuality {
    /// `fill`, `torque_phase` or `inertia_phase`.
    pub name: String,
    /// Duration, s.
    pub duration_s: f64,
    /// Jerk integral ∫ ȧ² dt over the phase (eq. 4.1), m²/s⁵.
    pub jerk_m2_s5: f64,
    /// Energy dissipated by the on-coming element (eq. 4.2), J.
    #[serde(rename = "on_coming_J")]
    pub on_coming_j: f64,
    /// Energy dissipated by the off-going element, J.
    #[serde(rename = "off_going_J")]
    pub off_going_j: f64,
}

/// One shift.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShiftQuality {
    /// `from->to`.
    pub shift: String,
    /// Up or down.
    pub direction: ShiftDirection,
    /// Command time, s.
    pub commanded_s: f64,
    /// Phases from the command to the new gear.
    pub phases: Vec<PhaseQuality>,
    /// Largest flare, rad/s (0 if none).
    pub flare_rad_s: f64,
    /// Largest tie-up torque, N·m (0 if none): the core's figure
    /// ([`shiftlab::shift::ShiftRecord::tieup_Nm`]).
    #[serde(rename = "tieup_Nm")]
    pub tieup_nm: f64,
    /// Downshifts: |slip| of the on-coming element when it begins to carry torque (speed
    /// matching; 0 when it locks at sync without slipping), in the element's own slip, rad/s.
    pub mismatch_rad_s: Option<f64>,
    /// Energy residual over the shift divided by the source work over it.
    pub energy_residual: f64,
    /// Whether the shift reached its new gear.
    pub completed: bool,
}

impl ShiftQuality {
    /// Command to new gear, s.
    pub fn total_s(&self) -> f64 {
        self.phases.iter().map(|p| p.duration_s).sum()
    }
}

/// The monitor `ShiftQuality(...)` in a scene's `controllers`: it measures every shift of the
/// run and adds the `shift_quality` section to `summary.json` and `shift_quality.md` to the run's
/// folder. It drives nothing.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "ShiftQuality", deny_unknown_fields)]
pub struct ShiftQualityMonitor {
    /// The input (turbine) member whose speed against the output's gives flare.
    #[serde(default = "turbine")]
    pub input: String,
}

impl Default for ShiftQualityMonitor {
    fn default() -> Self {
        ShiftQualityMonitor { input: turbine() }
    }
}

/// What the monitor knows of each shift of the scene, by index: the ratios of its gears.
struct Resolved {
    ratios: Vec<(f64, f64)>,
    input: shiftlab::network::MemberId,
    output: shiftlab::network::MemberId,
}

impl Control for ShiftQualityMonitor {
    const KIND: &'static str = "ShiftQuality";

    fn resolve(&self, ctx: &ResolveCtx<'_>) -> Result<Box<dyn Attach>, SceneError> {
        ctx.scene_controller()?;
        let input = ctx.member("input", &self.input)?;
        let tx = ctx.transmission()?;
        let output = tx.output;
        let ratios = tx
            .shifts
            .iter()
            .map(|s| {
                Ok((
                    ctx.gear_ratio("input", s.from, input, output)?,
                    ctx.gear_ratio("input", s.to, input, output)?,
                ))
            })
            .collect::<Result<_, SceneError>>()?;
        Ok(Box::new(Resolved {
            ratios,
            input,
            output,
        }))
    }

    fn add_systems(schedule: &mut Schedule) {
        schedule.add_systems(watch_shifts.in_set(TickSet::Record));
    }
}

impl Attach for Resolved {
    fn spawn(self: Box<Self>, ctx: &mut SpawnCtx<'_>) {
        // Which elements a shift hands over is known only when it starts: keep them all.
        let frictions: Vec<_> = ctx.parts().friction_ids().collect();
        for id in frictions {
            ctx.read_friction(id);
        }
        let watch = ShiftWatch {
            input: ctx.read_member(self.input),
            output: ctx.read_member(self.output),
            ratios: self.ratios,
            watches: Vec::new(),
            active: None,
        };
        ctx.world_mut().insert_resource(watch);
        ctx.world_mut()
            .resource_mut::<PlantReadings>()
            .want_energy();
    }
}

/// What the monitor measured, shift by shift (a resource of the world).
#[derive(Resource, Debug, Clone)]
pub struct ShiftWatch {
    input: Entity,
    output: Entity,
    ratios: Vec<(f64, f64)>,
    watches: Vec<Watch>,
    active: Option<usize>,
}

#[derive(Debug, Clone)]
struct Watch {
    shift: String,
    direction: ShiftDirection,
    commanded_s: f64,
    off: FrictionId,
    on: FrictionId,
    on_entity: Entity,
    ratio_from: f64,
    ratio_to: f64,
    flare: f64,
    mismatch: Option<f64>,
    last_slip_on: f64,
    /// The run's source work and energy residual at the end of the tick of the command, J.
    start_balance: Option<(f64, f64)>,
    /// The same at the end of the tick in which the shift reached its new gear.
    end_balance: Option<(f64, f64)>,
    /// When the shift reached its new gear, s.
    ended_s: Option<f64>,
}

/// Follows the shift in progress, at the end of every tick.
pub fn watch_shifts(
    state: Res<ShiftState>,
    mut watch: ResMut<ShiftWatch>,
    plans: Query<&ShiftPlan>,
    parts: Res<PartEntities>,
    readouts: Query<&Readout>,
    readings: Res<PlantReadings>,
) {
    let w = &mut *watch;
    let speed = |e: Entity| {
        readouts
            .get(e)
            .ok()
            .and_then(Readout::member)
            .map_or(f64::NAN, |m| m.speed)
    };
    let friction = |e: Entity| readouts.get(e).ok().and_then(Readout::friction);
    match (&state.active, w.active) {
        (Some(a), None) => {
            let Ok(plan) = plans.get(a.shift) else {
                return;
            };
            let on_entity = parts.friction(a.on_coming);
            let (ratio_from, ratio_to) = w.ratios[plan.index];
            w.watches.push(Watch {
                shift: format!(
                    "{}->{}",
                    state.gear_name(plan.from),
                    state.gear_name(plan.to)
                ),
                direction: plan.direction,
                commanded_s: a.commanded_s,
                off: a.off_going,
                on: a.on_coming,
                on_entity,
                ratio_from,
                ratio_to,
                flare: 0.0,
                mismatch: None,
                last_slip_on: 0.0,
                start_balance: readings.energy,
                end_balance: None,
                ended_s: None,
            });
            w.active = Some(w.watches.len() - 1);
        }
        (None, Some(k)) => {
            let end = state.phase_start_s;
            let watch = &mut w.watches[k];
            watch.ended_s = Some(end);
            watch.end_balance = readings.energy;
            if watch.direction == ShiftDirection::Down && watch.mismatch.is_none() {
                // It locked without slipping under load: the slip one tick before the lock.
                watch.mismatch = Some(watch.last_slip_on.abs());
            }
            w.active = None;
        }
        _ => {}
    }
    let Some(k) = w.active else { return };
    let (wt, wo) = (speed(w.input), speed(w.output));
    let watch = &mut w.watches[k];
    let Some(on) = friction(watch.on_entity) else {
        return;
    };
    let flare = match watch.direction {
        ShiftDirection::Up => wt - watch.ratio_from * wo,
        ShiftDirection::Down => wt - watch.ratio_to * wo,
    };
    watch.flare = watch.flare.max(flare);
    if watch.direction == ShiftDirection::Down && watch.mismatch.is_none() {
        if on.locked() {
            // Locked without having slipped under load: the slip it locked from.
            watch.mismatch = Some(watch.last_slip_on.abs());
        } else if on.torque_Nm.abs() > 1e-9 {
            watch.mismatch = Some(on.slip_rad_s.abs());
        }
    }
    if !on.locked() {
        watch.last_slip_on = on.slip_rad_s;
    }
}

/// Every shift of a finished run, measured: `None` when the run had no [`ShiftQualityMonitor`].
/// The phases, their times, jerk and on-coming energy, the tie-up and whether the shift completed
/// are the core's ([`ShiftState::shifts`], as in `summary.json`'s `shifts`); the monitor adds the
/// off-going energy, the flare against its own input member, the speed mismatch of a downshift
/// and the energy residual over the shift.
pub fn shifts_of(run: &RunResult) -> Option<Vec<ShiftQuality>> {
    let watch = run.world.get_resource::<ShiftWatch>()?;
    let state = run.shift.as_ref()?;
    let mut out = Vec::new();
    // The monitor starts a watch at every command, as the core starts a record.
    for (w, record) in watch.watches.iter().zip(&state.shifts) {
        let mut phases = Vec::new();
        for iv in state.phases_of(record) {
            let e0 = state.energies_at(iv.start_s);
            let e1 = state.energies_at(iv.end_s);
            let (on_j, off_j) = match (e0, e1) {
                (Some(a), Some(b)) => (
                    b[w.on.index()] - a[w.on.index()],
                    b[w.off.index()] - a[w.off.index()],
                ),
                _ => (f64::NAN, f64::NAN),
            };
            phases.push(PhaseQuality {
                name: iv.name.clone(),
                duration_s: iv.end_s - iv.start_s,
                jerk_m2_s5: run
                    .quality
                    .jerk_integral(iv.start_s, iv.end_s)
                    .unwrap_or(f64::NAN),
                on_coming_j: on_j,
                off_going_j: off_j,
            });
        }
        let start = w.start_balance;
        let end = w
            .end_balance
            .unwrap_or((run.energy.source_work_j, run.energy.residual_j));
        let energy_residual = match start {
            Some(start) => (end.1 - start.1).abs() / (end.0 - start.0).abs().max(1e-300),
            None => f64::NAN,
        };
        out.push(ShiftQuality {
            shift: w.shift.clone(),
            direction: w.direction,
            commanded_s: w.commanded_s,
            phases,
            flare_rad_s: w.flare,
            tieup_nm: record.tieup_Nm.unwrap_or(0.0),
            mismatch_rad_s: w.mismatch,
            energy_residual,
            completed: record.ended_s.is_some() && w.ended_s.is_some(),
        });
    }
    Some(out)
}

/// Runs `scene` with a [`ShiftQualityMonitor`] added to its controllers (unless it lists one) and
/// measures every shift.
pub fn run(
    app: &shiftlab::App,
    scene: &Scene,
) -> Result<(RunResult, Vec<ShiftQuality>), SceneError> {
    let mut scene = scene.clone();
    if !scene
        .controllers
        .iter()
        .any(|c| c.kind() == ShiftQualityMonitor::KIND)
    {
        scene.controllers.push(Tagged::new(
            ShiftQualityMonitor::KIND,
            Box::new(ShiftQualityMonitor::default())
                as Box<dyn shiftlab::shift::control::ControlSpec>,
        ));
    }
    let Loaded { resolved, .. } = app.rebuild(&scene)?;
    let result = Simulation::new(resolved).without_trace().run();
    let shifts = shifts_of(&result).unwrap_or_default();
    Ok((result, shifts))
}

/// The `shift_quality` section of `summary.json`: every shift's figures.
pub struct ShiftQualitySection;

impl SummarySection for ShiftQualitySection {
    fn key(&self) -> &'static str {
        "shift_quality"
    }

    fn value<'a>(&self, view: &'a RunView<'a>) -> Option<Box<dyn erased_serde::Serialize + 'a>> {
        shifts_of(view.run).map(|s| Box::new(s) as Box<dyn erased_serde::Serialize>)
    }
}

/// `shift_quality.md`: the table of every shift.
pub struct ShiftQualityReport;

impl Report for ShiftQualityReport {
    fn name(&self) -> &'static str {
        "shift quality table"
    }

    fn write(&self, view: &RunView<'_>, dir: &Path) -> std::io::Result<Vec<PathBuf>> {
        let Some(shifts) = shifts_of(view.run) else {
            return Ok(Vec::new());
        };
        let text = format!(
            "{}\n{}: run energy residual {:.1e}{}\n",
            markdown(&view.scene.name, &shifts),
            view.scene.name,
            view.run.energy.relative_residual,
            view.run
                .error
                .as_ref()
                .map_or(String::new(), |e| format!("; stopped: {e}"))
        );
        let path = dir.join("shift_quality.md");
        shiftlab::output::write_atomically(&path, |w| {
            std::io::Write::write_all(w, text.as_bytes())
        })?;
        Ok(vec![path])
    }
}

/// The table of `shifts` as Markdown, one row per phase.
pub fn markdown(label: &str, shifts: &[ShiftQuality]) -> String {
    const RPM: f64 = 30.0 / std::f64::consts::PI;
    let mut s = String::new();
    s += "| run | shift | phase | time ms | jerk m²/s⁵ | on-coming kJ | off-going kJ | flare rpm | tie-up N·m | on-coming slip at engagement rpm (downshifts) | energy residual |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for q in shifts {
        for (i, p) in q.phases.iter().enumerate() {
            let first = i == 0;
            s += &format!(
                "| {} | {} | {} | {:.1} | {:.2} | {:.2} | {:.2} | {} | {} | {} | {} |\n",
                if first { label } else { "" },
                if first {
                    format!("{} @ {:.2} s", q.shift, q.commanded_s)
                } else {
                    String::new()
                },
                p.name,
                p.duration_s * 1e3,
                p.jerk_m2_s5,
                p.on_coming_j / 1e3,
                p.off_going_j / 1e3,
                if first {
                    format!("{:.1}", q.flare_rad_s.max(0.0) * RPM)
                } else {
                    String::new()
                },
                if first {
                    format!("{:.1}", q.tieup_nm.max(0.0))
                } else {
                    String::new()
                },
                if first {
                    q.mismatch_rad_s
                        .map_or("-".into(), |m| format!("{:.1}", m * RPM))
                } else {
                    String::new()
                },
                if first {
                    format!("{:.1e}", q.energy_residual)
                } else {
                    String::new()
                },
            );
        }
        let total: f64 = q.total_s();
        s += &format!(
            "| | | **total** | {:.1} | {:.2} | {:.2} | {:.2} | | | | |\n",
            total * 1e3,
            q.phases.iter().map(|p| p.jerk_m2_s5).sum::<f64>(),
            q.phases.iter().map(|p| p.on_coming_j).sum::<f64>() / 1e3,
            q.phases.iter().map(|p| p.off_going_j).sum::<f64>() / 1e3,
        );
    }
    s
}
