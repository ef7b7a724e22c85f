//! The pictures of a sweep: jerk against clutch energy with the Pareto front, and each figure
//! against each parameter (the thesis's figs 4.2–4.3 are such curves).

use super::results::{CaseResult, Status};
use super::spec::SweepSpec;
use crate::output::plots::{PlotError, Series, framed_chart, panel_chart};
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

/// A parameter's column name as an axis name: the quantity in words and its unit after a
/// comma, as the other plots write them (`tp_slope_Nm_per_s` → `torque-phase slope, N·m/s`;
/// `bodies[vehicle].mass_kg` → `vehicle mass, kg`). A scene path keeps its last two meaningful
/// steps (list indices, kind and variant names, `signal`, `pid` and `actuator` are left out; a
/// `[name]` step reads as the name). A name without a known unit suffix keeps its words.
pub fn readable_name(column: &str) -> String {
    let steps: Vec<String> = column
        .split('.')
        .filter_map(|step| {
            let (head, picked) = match step.split_once('[') {
                Some((head, rest)) => (head, rest.trim_end_matches(']')),
                None => (step, ""),
            };
            if !picked.is_empty() && !picked.chars().all(|c| c.is_ascii_digit()) {
                return Some(picked.to_string());
            }
            let skip = [
                "signal",
                "pid",
                "actuator",
                "transmission",
                "parts",
                "channels",
            ];
            let variant = head.chars().next().is_some_and(|c| c.is_ascii_uppercase());
            (!head.is_empty() && !variant && !skip.contains(&head)).then(|| head.to_string())
        })
        .collect();
    let last = steps.last().cloned().unwrap_or_else(|| column.to_string());
    let (quantity, unit) = match crate::scene::reference::unit_of(&last) {
        Some((q, u)) => (q.to_string(), Some(u)),
        None => (last.clone(), None),
    };
    let words = |name: &str| -> String {
        let name = name
            .strip_prefix("tp_")
            .map(|r| format!("torque-phase {r}"))
            .or_else(|| {
                name.strip_prefix("ip_")
                    .map(|r| format!("inertia-phase {r}"))
            })
            .unwrap_or_else(|| name.to_string());
        name.replace('_', " ")
    };
    let mut text = words(&quantity);
    if steps.len() >= 2 {
        text = format!("{} {text}", words(&steps[steps.len() - 2]));
    }
    match unit {
        Some(u) => format!("{text}, {u}"),
        None => text,
    }
}

/// The part of the (energy, jerk) plane the Pareto plot shows: the extent of `front` (the points
/// to scale to) plus a quarter of its span or a tenth of its largest value on each side,
/// whichever is more, so that the front fills the axes and the cases far from it are left off
/// and counted.
fn front_box(front: &[(f64, f64)]) -> Option<((f64, f64), (f64, f64))> {
    let range = |v: &mut dyn Iterator<Item = f64>| {
        v.fold(None, |acc: Option<(f64, f64)>, x| match acc {
            None => Some((x, x)),
            Some((lo, hi)) => Some((lo.min(x), hi.max(x))),
        })
    };
    let pad = |(lo, hi): (f64, f64)| {
        let m = (0.25 * (hi - lo)).max(0.1 * lo.abs().max(hi.abs()));
        (lo - m, hi + m)
    };
    let e = range(&mut front.iter().map(|p| p.0))?;
    let j = range(&mut front.iter().map(|p| p.1))?;
    Some((pad(e), pad(j)))
}

/// Writes `pareto.png` and one `vs_<parameter>.png` per parameter into `dir`, each with its SVG
/// beside it; returns the files.
///
/// The Pareto plot is scaled to the front without its unstable end (see [`front_box`] and the
/// cap below); with an objective in the spec,
/// the winner of each load case (its lowest cost) is drawn as a large dot and named in the
/// legend (`limits_s`: each load case's shift-time limit, as for
/// [`crate::batch::best_per_load_case_within`]). The `vs_` plots name their parameter in words
/// with its unit ([`readable_name`]).
pub fn write_sweep_plots(
    spec: &SweepSpec,
    rows: &[CaseResult],
    limits_s: &[f64],
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let ok: Vec<&CaseResult> = rows.iter().filter(|r| r.status == Status::Ok).collect();
    if ok.is_empty() {
        return Ok(Vec::new());
    }
    let mut written = Vec::new();
    let by_id = |id: usize| {
        rows.iter()
            .find(|r| r.id == id)
            .expect("front ids are rows")
    };
    let point = |r: &CaseResult| (r.figures.energy_shift_J / 1e3, r.figures.jerk_shift);
    let front: Vec<(f64, f64)> = pareto_front(rows)
        .into_iter()
        .map(|id| point(by_id(id)))
        .collect();
    let winners: Vec<(usize, (f64, f64))> = spec
        .objective
        .as_ref()
        .map(|objective| {
            crate::batch::best_per_load_case_within(spec, objective, rows, limits_s)
                .iter()
                .map(|b| (b.id, point(by_id(b.id))))
                .collect()
        })
        .unwrap_or_default();
    // Unstable candidates can have jerk integrals a hundred times the rest, and the cheapest of
    // them sit on the front. Scaled to those, the useful end of the front would be a corner:
    // scale to the front points up to five times the 10th percentile of the jerk (all of them
    // if the spread is small), and to the winners.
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
    let mut scaled_to: Vec<(f64, f64)> = front.iter().copied().filter(|p| p.1 <= cap).collect();
    if scaled_to.is_empty() {
        scaled_to = front.clone();
    }
    scaled_to.extend(winners.iter().map(|(_, p)| *p));
    let frame = front_box(&scaled_to);
    let inside = |&(e, j): &(f64, f64)| match frame {
        Some(((e_lo, e_hi), (j_lo, j_hi))) => e >= e_lo && e <= e_hi && j >= j_lo && j <= j_hi,
        None => e.is_finite() && j.is_finite(),
    };
    let shown: Vec<(f64, f64)> = ok.iter().map(|r| point(r)).filter(inside).collect();
    let left_off = ok.len() - shown.len();
    let (energy_kj, jerk): (Vec<f64>, Vec<f64>) = shown.iter().copied().unzip();
    let front_shown: Vec<(f64, f64)> = front.iter().copied().filter(inside).collect();
    let (front_e, front_j): (Vec<f64>, Vec<f64>) = front_shown.iter().copied().unzip();
    let front_label = if front_shown.len() < front.len() {
        format!(
            "Pareto front ({} of {} cases)",
            front_shown.len(),
            front.len()
        )
    } else {
        format!("Pareto front ({} cases)", front.len())
    };
    // One series for the winners: a single winner is named, several (one per load case) counted.
    let winners_shown: Vec<&(usize, (f64, f64))> =
        winners.iter().filter(|(_, p)| inside(p)).collect();
    let (winner_e, winner_j): (Vec<f64>, Vec<f64>) = winners_shown.iter().map(|(_, p)| *p).unzip();
    let winner_label = match winners_shown.as_slice() {
        [(id, _)] => format!("winner: case {id}"),
        many => format!("winners of {} load cases", many.len()),
    };
    let mut series = vec![
        Series::dots(
            if left_off > 0 {
                format!("{} shown, {left_off} off axes", shown.len())
            } else {
                format!("{} cases", shown.len())
            },
            &energy_kj,
            &jerk,
        )
        .with_colour(0),
        Series::line(front_label, &front_e, &front_j).with_colour(1),
    ];
    if !winners_shown.is_empty() {
        series.push(
            Series::dots(winner_label, &winner_e, &winner_j)
                .with_colour(2)
                .with_radius(8),
        );
    }
    let title = format!(
        "{}: jerk against clutch energy, torque + inertia phase",
        spec.name
    );
    let files = match frame {
        Some((x_range, y_range)) => framed_chart(
            &dir.join("pareto.png"),
            &title,
            (
                "clutch energy (eq. 4.2), kJ",
                "jerk integral (eq. 4.1), m²/s⁵",
            ),
            &series,
            x_range,
            y_range,
        )?,
        None => panel_chart(
            &dir.join("pareto.png"),
            &title,
            "clutch energy (eq. 4.2), kJ",
            &[("jerk integral (eq. 4.1), m²/s⁵", series)],
        )?,
    };
    written.extend(files);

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
        let name = readable_name(&column);
        let file: String = column
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let (jerk_series, energy_series) = if single {
            (
                Series::line("jerk, TP + IP", &x, &j),
                Series::line("clutch energy, TP + IP", &x, &e),
            )
        } else {
            (
                Series::dots("jerk, TP + IP", &x, &j),
                Series::dots("clutch energy, TP + IP", &x, &e),
            )
        };
        written.extend(panel_chart(
            &dir.join(format!("vs_{file}.png")),
            &format!("Shift quality against {name}"),
            &name,
            &[
                ("jerk integral, m²/s⁵", vec![jerk_series]),
                ("clutch energy, kJ", vec![energy_series]),
            ],
        )?);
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
    fn parameter_names_read_as_words_with_units() {
        for (column, name) in [
            ("tp_slope_Nm_per_s", "torque-phase slope, N·m/s"),
            ("ip_ki_Pa_per_Nm_s", "inertia-phase ki, Pa/(N·m·s)"),
            ("tp_kd_Pa_s_per_Nm", "torque-phase kd, Pa·s/(N·m)"),
            ("mass_kg", "mass, kg"),
            ("grade_rad", "grade, rad"),
            ("throttle", "throttle"),
            ("bodies[vehicle].mass_kg", "vehicle mass, kg"),
            (
                "transmission.shifts[0].actuator.torque_phase.slope_Nm_per_s",
                "torque phase slope, N·m/s",
            ),
            ("channels[throttle].signal.Constant", "throttle"),
            ("road.grade_rad", "road grade, rad"),
        ] {
            assert_eq!(readable_name(column), name, "{column}");
        }
    }

    #[test]
    fn the_pareto_frame_holds_the_front_with_room_around_it() {
        let ((e_lo, e_hi), (j_lo, j_hi)) = front_box(&[(8.0, 10.0), (12.0, 2.0)]).unwrap();
        // Energy: a tenth of 12 beats a quarter of the span 4; jerk: a quarter of the span 8.
        assert!((e_lo - 6.8).abs() < 1e-12 && (e_hi - 13.2).abs() < 1e-12);
        assert!((j_lo - 0.0).abs() < 1e-12 && (j_hi - 12.0).abs() < 1e-12);
        // A single point gets a tenth of its value either side.
        let ((e_lo, e_hi), _) = front_box(&[(9.0, 3.0)]).unwrap();
        assert!((e_lo - 8.1).abs() < 1e-12 && (e_hi - 9.9).abs() < 1e-12);
        assert_eq!(front_box(&[]), None);
    }

    #[test]
    fn the_pareto_plot_frames_the_front_and_marks_the_winner() {
        let spec: SweepSpec = ron::from_str(
            r#"(name: "t", sampling: Random(count: 20, seed: 1),
                parameters: [(path: "x", values: Range(from: 0.0, to: 1.0, steps: 0), label: Some("tp_slope_Nm_per_s"))],
                objective: Some((jerk_scale_m2_s5: 1.0, energy_scale_J: 1000.0, include_after_lock: false)))"#,
        )
        .unwrap();
        // 18 well-behaved cases, and 2 unstable ones that are cheap in energy (so on the front)
        // but have a hundred times the jerk.
        let mut rows: Vec<CaseResult> = (0..18)
            .map(|i| {
                let f = f64::from(i);
                row(
                    i as usize,
                    8000.0 + 100.0 * f,
                    2.0 + (f - 9.0).powi(2) / 8.0,
                )
            })
            .collect();
        rows.push(row(18, 3000.0, 900.0));
        rows.push(row(19, 3500.0, 800.0));
        for r in &mut rows {
            r.params = vec![r.id as f64 / 20.0];
        }
        // The cost is jerk + energy in kJ; the winner has the least.
        let winner = (0..18)
            .min_by(|&a, &b| {
                let cost =
                    |i: usize| rows[i].figures.jerk_shift + rows[i].figures.energy_shift_J / 1e3;
                cost(a).total_cmp(&cost(b))
            })
            .unwrap();
        let dir = std::env::temp_dir().join(format!("shiftlab_sweep_plots_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let written = write_sweep_plots(&spec, &rows, &[], &dir).unwrap();
        assert_eq!(
            written.len(),
            4,
            "pareto and one vs_ plot, PNG and SVG: {written:?}"
        );
        let svg = std::fs::read_to_string(dir.join("pareto.svg")).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let texts: Vec<&str> = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text().map(str::trim))
            .collect();
        assert!(
            texts.contains(&format!("winner: case {winner}").as_str()),
            "{texts:?}"
        );
        let shown_label = texts
            .iter()
            .find(|t| t.contains(" shown, "))
            .expect("the count of cases off the axes");
        let numbers: Vec<usize> = shown_label
            .split(|c: char| !c.is_ascii_digit())
            .filter_map(|n| n.parse().ok())
            .collect();
        assert_eq!(numbers.iter().sum::<usize>(), 20, "{shown_label}");
        assert!(
            numbers[1] >= 2,
            "the unstable cases are off the axes: {shown_label}"
        );
        // The small dots drawn in the plotting area are the cases shown; the winner is one large dot.
        let circles = |r: &str| {
            doc.descendants()
                .filter(|n| n.has_tag_name("circle") && n.attribute("r") == Some(r))
                .filter(|n| {
                    n.attribute("cx")
                        .and_then(|x| x.parse::<f64>().ok())
                        .is_some_and(|x| x < 960.0)
                })
                .count()
        };
        assert_eq!(circles("3"), numbers[0]);
        assert_eq!(circles("8"), 1);
        let vs = std::fs::read_to_string(dir.join("vs_tp_slope_Nm_per_s.svg")).unwrap();
        assert!(vs.contains("Shift quality against torque-phase slope, N·m/s"));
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
