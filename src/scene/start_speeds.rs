//! Start speeds against the rigid couplings. At t = 0 the plant projects the start speeds
//! M-orthogonally onto the couplings (a momentum-weighted compromise), so a start speed that a
//! coupling contradicts (a grounded member at 700 rpm, a gear whose two sides were given speeds
//! that do not match its ratio) would be changed without a word. This finds such a speed before
//! the run, so the scene can say where it is written.

use crate::network::{ModeMatrices, Network};

/// Relative change (of the speed, or of 1 rad/s for small speeds) that counts as moved: far above
/// the projection's round-off, far below any speed a scene means.
const MOVED: f64 = 1e-9;

/// A start speed the couplings would change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovedSpeed {
    /// Index of the member (or body) in the network.
    pub member: usize,
    /// The speed written, rad/s (m/s for a body).
    pub written: f64,
    /// The speed it would start at, rad/s (m/s for a body).
    pub start: f64,
}

/// The first member whose written start speed the rigid couplings would change, if any.
/// `speeds` holds every member's start speed (0 where none was written), `written` whether the
/// scene gave one. Members in no coupling keep their speed whatever it is, so a network whose
/// given speeds all lie outside the couplings (the usual engine at idle) costs no factorisation.
pub fn first_moved(net: &Network, speeds: &[f64], written: &[bool]) -> Option<MovedSpeed> {
    let mut coupled = vec![false; net.members.len()];
    for c in &net.constraints {
        for &(m, _) in &c.terms {
            coupled[m] = true;
        }
    }
    let at_risk = |i: usize| written[i] && coupled[i];
    if !(0..speeds.len()).any(|i| at_risk(i) && speeds[i] != 0.0) {
        return None;
    }
    let mut start = speeds.to_vec();
    ModeMatrices::new(net, 0).project(&mut start);
    (0..speeds.len())
        .filter(|&i| at_risk(i))
        .find(|&i| (start[i] - speeds[i]).abs() > MOVED * speeds[i].abs().max(1.0))
        .map(|i| MovedSpeed {
            member: i,
            written: speeds[i],
            start: start[i],
        })
}

/// The couplings of `net` that involve member `i`, as `` `name` `` for a message.
pub fn couplings_of(net: &Network, i: usize) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for c in &net.constraints {
        let name = format!("`{}`", c.name);
        if c.terms.iter().any(|&(m, _)| m == i) && !names.contains(&name) {
            names.push(name);
        }
    }
    names
}

/// The scene's start speeds checked against its couplings: an error at the first start speed
/// written that they would change. `speeds` are the built start speeds, members then bodies.
pub fn check(
    scene: &super::Scene,
    map: &super::error::SourceMap,
    net: &Network,
    speeds: &[f64],
) -> Result<(), super::SceneError> {
    use super::error::Step;
    let written: Vec<bool> = scene
        .members
        .iter()
        .map(|m| m.speed_rad_s.is_some() || m.speed_rpm.is_some())
        .chain(scene.bodies.iter().map(|b| b.speed_m_s != 0.0))
        .collect();
    let Some(moved) = first_moved(net, speeds, &written) else {
        return Ok(());
    };
    let i = moved.member;
    let (list, index, field, unit) = match scene.members.get(i) {
        Some(m) if m.speed_rpm.is_some() => ("members", i, "speed_rpm", "rad/s"),
        Some(_) => ("members", i, "speed_rad_s", "rad/s"),
        None => ("bodies", i - scene.members.len(), "speed_m_s", "m/s"),
    };
    let name = &net.members[i].name;
    Err(map.error_path(
        &[Step::Field(list), Step::Index(index), Step::Field(field)],
        &format!("{name}.{field}"),
        format!(
            "`{name}` is given a start speed of {} {unit}, but the rigid couplings it is in ({}) \
             and the other start speeds would start it at {} {unit}: give the members it is \
             coupled to start speeds that agree with it, or give it none",
            moved.written,
            couplings_of(net, i).join(", "),
            // Round-off of the projection below 1e-12 is no speed.
            if moved.start.abs() < 1e-12 {
                0.0
            } else {
                moved.start
            }
        ),
    ))
}
