//! Limits a run is checked against: before it starts (the memory its recording will hold) and
//! once at its end (a run can reach its end time and still give figures that cannot be trusted,
//! and then it must say so rather than succeed).

use crate::network::EnergyBalance;
use bevy_ecs::prelude::*;

/// Residuals at or below this, J, pass whatever their relative size: a run in which almost no
/// energy flows (no source, nothing moving) has a relative residual of round-off over nothing.
pub const ENERGY_RESIDUAL_FLOOR_J: f64 = 1e-9;

/// What a run must satisfy.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
#[allow(non_snake_case)] // names carry their units
pub struct RunLimits {
    /// Largest relative energy residual (`energy_balance.relative_residual`: the residual over
    /// the largest of the source work, the initial kinetic energy and the initial stored
    /// energy) a run may end with.
    pub max_energy_residual: f64,
    /// Largest memory the recording may hold, MB (10^6 bytes).
    pub max_memory_MB: f64,
}

impl RunLimits {
    /// Why the result of a run that ended at `end_s` with `energy` cannot be trusted, if it
    /// cannot. A NaN residual fails too.
    pub fn verdict(&self, end_s: f64, energy: &EnergyBalance) -> Option<String> {
        let small_enough = energy.relative_residual <= self.max_energy_residual
            || energy.residual_j.abs() <= ENERGY_RESIDUAL_FLOOR_J;
        (!small_enough).then(|| {
            format!(
                "at t = {end_s:.6} s, the end of the run: the energy balance does not close: \
                 {:.3e} J unaccounted for, {:.3e} of the energy brought in, beyond the limit of \
                 {:e} (solver.max_energy_residual); the figures cannot be trusted: tighten \
                 solver.rtol and solver.atol (or lower solver.max_step_s), or raise the limit \
                 if the scene means it",
                energy.residual_j, energy.relative_residual, self.max_energy_residual
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn balance(residual_j: f64, relative_residual: f64) -> EnergyBalance {
        EnergyBalance {
            source_work_j: 1.0,
            kinetic_change_j: 0.0,
            stored_change_j: 0.0,
            losses_j: Vec::new(),
            residual_j,
            relative_residual,
        }
    }

    #[test]
    fn a_residual_beyond_the_limit_fails_and_round_off_over_nothing_does_not() {
        let checks = RunLimits {
            max_energy_residual: 1e-3,
            max_memory_MB: 1000.0,
        };
        assert_eq!(checks.verdict(6.0, &balance(1e-4, 1e-4)), None);
        let e = checks.verdict(6.0, &balance(0.7, 0.7)).expect("fails");
        assert!(e.starts_with("at t = 6.000000 s"), "{e}");
        assert!(e.contains("solver.max_energy_residual"), "{e}");
        assert!(checks.verdict(6.0, &balance(f64::NAN, f64::NAN)).is_some());
        assert_eq!(checks.verdict(6.0, &balance(1e-12, 1e288)), None);
    }
}
