//! The per-load-case shift-time limit of an objective's baseline: the baseline scene (e.g. the
//! open-loop shift) run in each load case of the sweep, its shift time plus the margin.

use super::cases::load_case_count;
use super::runner::run_case;
use super::spec::{Baseline, SweepSpec};
use crate::App;

/// The baseline's shift in one load case.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineShift {
    /// The load case's values, in `load_cases` order.
    pub load: Vec<f64>,
    /// The baseline's shift time there (torque-phase start to lock), s; NaN where it does not
    /// make the scored shift.
    pub shift_time_s: f64,
    /// The limit a candidate must meet, s: shift time + margin; infinite where the baseline
    /// does not shift (nothing to compare with).
    pub limit_s: f64,
}

/// Checks before a sweep that its objective's baseline (if any) can run: the scene loads and has
/// every path of the sweep's fixed settings and load cases. The message names the file.
pub fn check_baseline(app: &App, spec: &SweepSpec) -> Result<(), String> {
    match spec.objective.as_ref().and_then(|o| o.baseline.as_ref()) {
        Some(b) => baseline_cases(app, spec, b).map(|_| ()),
        None => Ok(()),
    }
}

/// The baseline scene, loaded and checked, and the sweep of one case per load case it runs.
fn baseline_cases(
    app: &App,
    spec: &SweepSpec,
    baseline: &Baseline,
) -> Result<(crate::scene::Scene, SweepSpec), String> {
    let path = std::path::Path::new(&baseline.scene);
    let scene = app
        .load_file(path)
        .map_err(|e| format!("objective baseline: {e}"))?
        .scene;
    // The same load cases and fixed settings, no tuned parameters: one case per load case.
    let loads = SweepSpec {
        name: format!("{} (baseline)", spec.name),
        set: spec.set.clone(),
        load_cases: spec.load_cases.clone(),
        shift: spec.shift,
        ..SweepSpec::default()
    };
    super::runner::check_sweep(&scene, &loads)
        .map_err(|e| format!("objective baseline {}: {e}", baseline.scene))?;
    Ok((scene, loads))
}

/// Runs `baseline.scene` in every load case of `spec` (with the spec's fixed settings and the
/// load case's values) and gives each load case's limit, in load-case order. Errors name the
/// scene file and what failed (a file that does not load, a path of the sweep that the baseline
/// scene lacks).
pub fn baseline_shifts(
    app: &App,
    spec: &SweepSpec,
    baseline: &Baseline,
) -> Result<Vec<BaselineShift>, String> {
    let (scene, loads) = baseline_cases(app, spec, baseline)?;
    (0..load_case_count(&loads))
        .map(|k| {
            let r = run_case(app, &scene, &loads, k, None);
            // A run that fails after its shift (a later runaway) still gives the shift's time.
            let t = r.figures.shift_time_s;
            Ok(BaselineShift {
                load: r.params,
                shift_time_s: t,
                limit_s: if t.is_finite() {
                    t + baseline.margin_s
                } else {
                    f64::INFINITY
                },
            })
        })
        .collect()
}
