//! Health checks of the state and its slope: non-finite values and runaway speeds stop a run
//! with an error that names the member or state and the mode.

use super::Plant;
use super::error::PlantError;

impl Plant {
    /// A non-finite slope at the current state, reported with the member it acts on, the force
    /// elements that act on that member and the mode.
    pub(super) fn check_slope(&self) -> Result<(), PlantError> {
        let n = self.layout.n_members;
        let slope = &self.slope.values;
        let Some(i) = slope[..self.layout.n_controlled]
            .iter()
            .position(|v| !v.is_finite())
        else {
            return Ok(());
        };
        let what = if i < n {
            let acting: Vec<&str> = self
                .net
                .forces
                .iter()
                .filter(|f| f.members().contains(&i))
                .map(|f| f.name())
                .collect();
            format!(
                "the acceleration of member '{}' is {} (forces on it from {})",
                self.net.members[i].name,
                slope[i],
                if acting.is_empty() {
                    "no force element".to_string()
                } else {
                    acting.join(", ")
                }
            )
        } else {
            format!("the rate of state {i} is {}", slope[i])
        };
        Err(PlantError::NonFinite {
            time_s: self.t,
            what,
            mode: self.mode_name(),
        })
    }

    /// An error when a controlled state is not finite or a member's speed is beyond
    /// `max_speed` (rad/s or m/s).
    pub(super) fn check_finite(&self) -> Result<(), PlantError> {
        // Almost always all is well: a test without early exit (so without a branch per state)
        // says so; only otherwise is the first offender looked for.
        let (speeds, rest) = self.y[..self.layout.n_controlled].split_at(self.layout.n_members);
        let max = self.opts.max_speed;
        let speeds_ok = speeds.iter().fold(true, |ok, v| {
            ok & (v.abs() <= max) & (v.abs() < f64::INFINITY)
        });
        let rest_ok = rest
            .iter()
            .fold(true, |ok, v| ok & (v.abs() < f64::INFINITY));
        if speeds_ok && rest_ok {
            return Ok(());
        }
        self.first_non_finite()
    }

    /// The error for the first state that fails [`Plant::check_finite`]'s test, if any.
    #[cold]
    fn first_non_finite(&self) -> Result<(), PlantError> {
        for (i, v) in self.y[..self.layout.n_controlled].iter().enumerate() {
            let bad =
                !v.is_finite() || (i < self.layout.n_members && v.abs() > self.opts.max_speed);
            if bad {
                let what = if i < self.layout.n_members && v.is_finite() {
                    let m = &self.net.members[i];
                    format!(
                        "the speed of member '{}' ran away: {v} {}, beyond the limit of ±{} \
                         (solver.max_speed_rad_s)",
                        m.name,
                        if m.translating { "m/s" } else { "rad/s" },
                        self.opts.max_speed
                    )
                } else if i < self.layout.n_members {
                    format!("the speed of member '{}' is {v}", self.net.members[i].name)
                } else {
                    format!("state {i} is {v}")
                };
                return Err(PlantError::NonFinite {
                    time_s: self.t,
                    what,
                    mode: self.mode_name(),
                });
            }
        }
        Ok(())
    }
}
