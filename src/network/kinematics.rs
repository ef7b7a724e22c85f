//! Kinematics of a gear: the speed ratio the rigid couplings and a set of locked friction elements
//! impose between two members. A gear of an application chart is a set of applied elements; with
//! them locked, the gearbox between input and output must keep exactly one degree of freedom, and
//! the ratio is read off the null space of the constraint matrix G (the same G the mode matrices
//! factor, [`super::ModeMatrices`]).

use super::topology::Network;
use crate::math::linalg::null_space;
use nalgebra::DMatrix;

/// Why a gear has no single ratio.
#[derive(Debug, Clone, PartialEq)]
pub enum KinematicsError {
    /// The locked set leaves the output free to turn with the input held (a neutral), or the
    /// input free with the output held.
    NotOneDof,
    /// The locked set holds the output still (a tie-up or park).
    OutputHeld,
}

impl std::fmt::Display for KinematicsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KinematicsError::NotOneDof => write!(
                f,
                "input and output speeds are not tied by one ratio (a neutral)"
            ),
            KinematicsError::OutputHeld => write!(f, "the output cannot turn (tie-up)"),
        }
    }
}

/// Admissible speeds with the elements `locked` (indices into `net.frictions`) locked: an
/// orthonormal basis of the null space of G, one column per degree of freedom.
pub fn admissible_speeds(net: &Network, locked: &[usize]) -> DMatrix<f64> {
    let n = net.members.len();
    let mut rows = net.coupling_rows();
    rows.extend(locked.iter().map(|&i| net.lock_row(i)));
    let g = DMatrix::from_fn(rows.len(), n, |i, j| rows[i][j]);
    null_space(&g).1
}

/// Speed ratio ω_input / ω_output with the elements `locked` locked (the published gear ratio
/// when `input` is the turbine and `output` the output shaft).
///
/// The rows of the null-space basis N for the two members must be parallel, `N_in = r·N_out`,
/// for the two speeds to be tied by one ratio r whatever the other members (engine, wheel) do;
/// a relative deviation above 1e-9 is a neutral.
pub fn gear_ratio(
    net: &Network,
    locked: &[usize],
    input: usize,
    output: usize,
) -> Result<f64, KinematicsError> {
    let basis = admissible_speeds(net, locked);
    let a = basis.row(input).transpose();
    let b = basis.row(output).transpose();
    let bb = b.dot(&b);
    if bb < 1e-24 {
        return Err(KinematicsError::OutputHeld);
    }
    let r = a.dot(&b) / bb;
    let residual = (&a - &b * r).norm();
    if residual > 1e-9 * a.norm().max(b.norm()) {
        return Err(KinematicsError::NotOneDof);
    }
    Ok(r)
}

/// Slip speed of every friction element per unit output speed, in the gear given by `locked`
/// (`ω_a − ω_b` over ω_output; zero for a locked element). `None` where the gear has no single
/// ratio.
pub fn relative_slips(
    net: &Network,
    locked: &[usize],
    input: usize,
    output: usize,
) -> Option<Vec<f64>> {
    gear_ratio(net, locked, input, output).ok()?;
    let basis = admissible_speeds(net, locked);
    let b = basis.row(output).transpose();
    // Speeds of the gearbox with the output at 1 rad/s: the null-space combination along N_out.
    let w = &basis * (&b / b.dot(&b));
    Some(
        net.frictions
            .iter()
            .map(|f| w[f.a] - f.b.map_or(0.0, |b| w[b]))
            .collect(),
    )
}
