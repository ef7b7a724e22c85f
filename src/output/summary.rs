//! `summary.json`: events, phase times, shift quality per phase and the energy balance of a run.

use crate::metrics::{PhaseQuality, phase_quality};
use crate::network::{EnergyBalance, SolverStats};
use crate::scene::Scene;
use crate::shift::PhaseInterval;
use crate::sim::{LoggedEvent, RunResult};
use serde::Serialize;
use std::collections::BTreeMap;

/// Length of the window after the lock in which the driveline settles into the new gear, s. The
/// thesis counts jerk in the torque and inertia phases only (eq. 4.1); a controller can look good
/// there by leaving a transient for after the lock, so the summary also reports this window.
pub const AFTER_LOCK_WINDOW_S: f64 = 0.5;

/// A shift command.
#[derive(Debug, Clone, Serialize)]
pub struct CommandRecord {
    /// Command time, s.
    pub time_s: f64,
    /// Which shift (`first->second`).
    pub shift: String,
}

/// The summary of one run; its JSON form is a stable contract that other tools read.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Simulated end time, s.
    pub end_time_s: f64,
    /// Why the run stopped early, or why its result cannot be trusted, if either.
    pub error: Option<String>,
    /// Network events.
    pub events: Vec<LoggedEvent>,
    /// Shift commands.
    pub shift_commands: Vec<CommandRecord>,
    /// Every phase interval in order.
    pub phase_intervals: Vec<PhaseInterval>,
    /// Figures of the first shift: `torque_phase`, `inertia_phase`, `shift` (the two together) and
    /// `after_lock` (the [`AFTER_LOCK_WINDOW_S`] after the lock; its clutch energy is null, the
    /// on-coming clutch being locked).
    pub phases: BTreeMap<String, PhaseQuality>,
    /// Energy bookkeeping.
    pub energy_balance: EnergyBalance,
    /// Solver work.
    pub solver: SolverStats,
}

impl Summary {
    /// The summary of `run` of `scene`.
    pub fn from_run(scene: &Scene, run: &RunResult) -> Self {
        let mut phases = BTreeMap::new();
        let mut commands = Vec::new();
        let mut intervals = Vec::new();
        if let Some(shift) = &run.shift {
            commands = shift
                .commands
                .iter()
                .map(|(t, s)| CommandRecord {
                    time_s: *t,
                    shift: s.clone(),
                })
                .collect();
            intervals = shift.intervals.clone();
            let on_coming = scene
                .transmission
                .as_ref()
                .and_then(|tx| tx.shifts.first())
                .and_then(|s| run.friction_names.iter().position(|n| *n == s.on_coming));
            if let Some(on) = on_coming {
                let tp = shift.interval("torque_phase").cloned();
                let ip = shift.interval("inertia_phase").cloned();
                if let Some(tp) = &tp {
                    phases.insert(
                        "torque_phase".into(),
                        phase_quality(&run.quality, shift, tp, on),
                    );
                }
                if let Some(ip) = &ip {
                    phases.insert(
                        "inertia_phase".into(),
                        phase_quality(&run.quality, shift, ip, on),
                    );
                }
                if let Some(ip) = &ip
                    && ip.end_s + AFTER_LOCK_WINDOW_S <= run.end_time_s
                {
                    let after = PhaseInterval {
                        name: "after_lock".into(),
                        start_s: ip.end_s,
                        end_s: ip.end_s + AFTER_LOCK_WINDOW_S,
                    };
                    let mut q = phase_quality(&run.quality, shift, &after, on);
                    q.clutch_energy_J = f64::NAN;
                    phases.insert("after_lock".into(), q);
                }
                if let (Some(tp), Some(ip)) = (tp, ip) {
                    let whole = PhaseInterval {
                        name: "shift".into(),
                        start_s: tp.start_s,
                        end_s: ip.end_s,
                    };
                    phases.insert(
                        "shift".into(),
                        phase_quality(&run.quality, shift, &whole, on),
                    );
                }
            }
        }
        Summary {
            scene: scene.name.clone(),
            end_time_s: run.end_time_s,
            error: run.error.clone(),
            events: run.events.clone(),
            shift_commands: commands,
            phase_intervals: intervals,
            phases,
            energy_balance: run.energy.clone(),
            solver: run.stats,
        }
    }

    /// One line for people.
    pub fn headline(&self) -> String {
        let mut s = format!("{}: {} events", self.scene, self.events.len());
        if let Some(c) = self.shift_commands.first() {
            s += &format!(", {} commanded at {:.3} s", c.shift, c.time_s);
        }
        for name in ["torque_phase", "inertia_phase"] {
            if let Some(p) = self.phases.get(name) {
                s += &format!(
                    "; {name} {:.1} ms, jerk {:.2} m²/s⁵, clutch {:.2} kJ",
                    p.duration_s * 1e3,
                    p.jerk_integral_m2_s5,
                    p.clutch_energy_J / 1e3
                );
            }
        }
        s += &format!(
            "; energy residual {:.1e}",
            self.energy_balance.relative_residual
        );
        s
    }
}
