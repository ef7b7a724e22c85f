//! The pictures of a sweep: jerk against clutch energy with the Pareto front, and each figure
//! against each parameter (the thesis's figs 4.2–4.3 are such curves).

use super::results::{CaseResult, Status};
use super::spec::SweepSpec;
use crate::output::plots::{PlotError, Series, panel_chart};
use std::path::{Path, PathBuf};

/// The ids of the cases on the Pareto front of (clutch energy, jerk) over the shift: no other
/// finished case has less of both. Sorted by rising energy.
pub fn pareto_front(rows: &[CaseResult]) -> Vec<usize> {
    let mut ok: Vec<&CaseResult> = rows
        .iter()
        .filter(|r| r.status == Status::Ok)
        .filter(|r| r.figures.energy_shift_J.is_finite() && r.figures.jerk_shift.is_finite())
        .collect();
    ok.sort_by(|a, b| {
        a.figures
            .energy_shift_J
            .total_cmp(&b.figures.energy_shift_J)
            .then(a.figures.jerk_shift.total_cmp(&b.figures.jerk_shift))
    });
    let mut front = Vec::new();
    let mut best_jerk = f64::INFINITY;
    for r in ok {
        if r.figures.jerk_shift < best_jerk {
            best_jerk = r.figures.jerk_shift;
            front.push(r.id);
        }
    }
    front
}

/// Writes `pareto.png` and one `vs_<parameter>.png` per parameter into `dir`; returns the files.
pub fn write_sweep_plots(
    spec: &SweepSpec,
    rows: &[CaseResult],
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let ok: Vec<&CaseResult> = rows.iter().filter(|r| r.status == Status::Ok).collect();
    if ok.is_empty() {
        return Ok(Vec::new());
    }
    let mut written = Vec::new();
    let front = pareto_front(rows);
    let by_id = |id: usize| {
        rows.iter()
            .find(|r| r.id == id)
            .expect("front ids are rows")
    };
    // Unstable candidates can have jerk integrals a hundred times the rest; scaled to them, the
    // well-behaved cases would sit in a flat line at the bottom. Show up to five times the 10th
    // percentile (or everything, if the spread is small) and say how many lie above.
    let mut sorted: Vec<f64> = ok
        .iter()
        .map(|r| r.figures.jerk_shift)
        .filter(|j| j.is_finite())
        .collect();
    sorted.sort_by(f64::total_cmp);
    let q10 = sorted
        .get(sorted.len() / 10)
        .copied()
        .unwrap_or(f64::INFINITY);
    let cap = if sorted.last().is_some_and(|&top| top <= 5.0 * q10) {
        f64::INFINITY
    } else {
        5.0 * q10
    };
    let shown: Vec<&&CaseResult> = ok.iter().filter(|r| r.figures.jerk_shift <= cap).collect();
    let above = ok.len() - shown.len();
    let front: Vec<usize> = front
        .into_iter()
        .filter(|&id| by_id(id).figures.jerk_shift <= cap)
        .collect();
    let energy_kj: Vec<f64> = shown
        .iter()
        .map(|r| r.figures.energy_shift_J / 1e3)
        .collect();
    let jerk: Vec<f64> = shown.iter().map(|r| r.figures.jerk_shift).collect();
    let front_e: Vec<f64> = front
        .iter()
        .map(|&id| by_id(id).figures.energy_shift_J / 1e3)
        .collect();
    let front_j: Vec<f64> = front
        .iter()
        .map(|&id| by_id(id).figures.jerk_shift)
        .collect();
    let path = dir.join("pareto.png");
    let title = format!(
        "{}: jerk against clutch energy, torque + inertia phase",
        spec.name
    );
    panel_chart(
        &path,
        &title,
        "clutch energy (eq. 4.2), kJ",
        &[(
            "jerk integral (eq. 4.1), m²/s⁵",
            vec![
                Series {
                    label: if above > 0 {
                        format!("{} cases ({above} above)", shown.len())
                    } else {
                        format!("{} cases", shown.len())
                    },
                    x: &energy_kj,
                    y: &jerk,
                    dots: true,
                },
                Series {
                    label: format!("Pareto front ({} shown)", front.len()),
                    x: &front_e,
                    y: &front_j,
                    dots: false,
                },
            ],
        )],
    )?;
    written.push(path);

    let single = spec.load_cases.is_empty() && spec.parameters.len() == 1;
    for (k, p) in spec.all_parameters().enumerate() {
        let mut pts: Vec<(f64, f64, f64)> = ok
            .iter()
            .map(|r| {
                (
                    r.params[k],
                    r.figures.jerk_shift,
                    r.figures.energy_shift_J / 1e3,
                )
            })
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let j: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let e: Vec<f64> = pts.iter().map(|p| p.2).collect();
        let column = p.column();
        let file: String = column
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let path = dir.join(format!("vs_{file}.png"));
        panel_chart(
            &path,
            &format!("Shift quality against {column}"),
            &column,
            &[
                (
                    "jerk integral, m²/s⁵",
                    vec![Series {
                        label: "jerk, TP + IP".into(),
                        x: &x,
                        y: &j,
                        dots: !single,
                    }],
                ),
                (
                    "clutch energy, kJ",
                    vec![Series {
                        label: "clutch energy, TP + IP".into(),
                        x: &x,
                        y: &e,
                        dots: !single,
                    }],
                ),
            ],
        )?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::results::Figures;

    fn row(id: usize, energy: f64, jerk: f64) -> CaseResult {
        CaseResult {
            id,
            params: vec![],
            status: Status::Ok,
            error: None,
            figures: Figures {
                energy_shift_J: energy,
                jerk_shift: jerk,
                ..Figures::missing()
            },
        }
    }

    #[test]
    fn pareto_front_keeps_exactly_the_undominated_cases() {
        let rows = vec![
            row(0, 10.0, 5.0),
            row(1, 8.0, 7.0),
            row(2, 12.0, 4.0),
            row(3, 11.0, 6.0), // dominated by 0
            row(4, 8.0, 9.0),  // dominated by 1
            row(5, 20.0, 4.0), // dominated by 2
            CaseResult {
                status: Status::Failed,
                ..row(6, 1.0, 1.0)
            },
        ];
        assert_eq!(pareto_front(&rows), vec![1, 0, 2]);
    }
}
