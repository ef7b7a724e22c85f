//! How much memory a run's recording holds, worked out before the run from the trace's row width
//! and row count, so that a run that would not fit stops with an error that says what to change
//! instead of reserving gigabytes (1e8 ticks asked for 24 GB) or filling the machine as it goes.

/// Rows of a streamed trace that are also kept in memory for the plots: every k-th row, k chosen
/// so that at most this many are kept (far more points than a plot is wide).
pub const PLOT_ROWS: u64 = 20_000;

/// Bytes per recorded number.
const VALUE_BYTES: u64 = 8;
/// Bytes per row besides its numbers: the index of its phase name.
const PHASE_BYTES: u64 = 2;
/// Bytes the shift-quality meter keeps per tick: time, acceleration and cumulative jerk integral.
const METER_BYTES_PER_TICK: u64 = 24;

/// Bytes a trace held in memory takes for `rows` rows of `width` numbers (`time_s` included):
/// the rows themselves and the column views the plots and the summary's readers build from them
/// (a second copy). Saturates instead of overflowing.
pub fn held_trace_bytes(width: usize, rows: u64) -> u64 {
    let row = (width as u64)
        .saturating_mul(VALUE_BYTES)
        .saturating_add(PHASE_BYTES);
    rows.saturating_mul(row).saturating_mul(2)
}

/// Bytes the shift-quality meter holds over `ticks` ticks, with room for its vectors' growth
/// (they double when full).
pub fn meter_bytes(ticks: u64) -> u64 {
    ticks.saturating_mul(METER_BYTES_PER_TICK).saturating_mul(2)
}

/// Rows kept in memory of a trace of `rows` rows streamed to disk: every
/// [`thinning`]`(rows)`-th one.
pub fn thinned_rows(rows: u64) -> u64 {
    rows.div_ceil(thinning(rows))
}

/// Every how many rows a streamed trace of `rows` rows keeps one in memory for the plots.
pub fn thinning(rows: u64) -> u64 {
    rows.div_ceil(PLOT_ROWS).max(1)
}

/// What a run will record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordingPlan {
    /// Numbers per trace row, `time_s` included.
    pub width: usize,
    /// Trace rows (0 without a trace).
    pub rows: u64,
    /// Ticks of the run, each of which the quality meter samples (0 without a vehicle).
    pub metered_ticks: u64,
    /// The trace's rows go to disk as they are recorded; only a thinned copy stays.
    pub streamed: bool,
    /// Record every this many ticks (for the advice in a message).
    pub record_every: u64,
}

impl RecordingPlan {
    /// Bytes the trace holds.
    pub fn trace_bytes(&self) -> u64 {
        let rows = if self.streamed {
            thinned_rows(self.rows)
        } else {
            self.rows
        };
        held_trace_bytes(self.width, rows)
    }

    /// Bytes the whole recording holds.
    pub fn bytes(&self) -> u64 {
        self.trace_bytes()
            .saturating_add(meter_bytes(self.metered_ticks))
    }

    /// Checks the plan against `max_MB` (10^6 bytes); the error says what takes the memory and
    /// what to change.
    #[allow(non_snake_case)] // the unit is part of the name
    pub fn check(&self, max_MB: f64) -> Result<(), String> {
        let cap = max_MB * 1e6;
        if (self.bytes() as f64) <= cap {
            return Ok(());
        }
        let mb = |b: u64| b as f64 / 1e6;
        let meter = meter_bytes(self.metered_ticks);
        let mut advice = Vec::new();
        if meter as f64 >= cap {
            // Nothing about the trace helps: the samples alone are too many.
            advice.push("shorten the run".to_string());
        } else if !self.streamed && self.rows > 0 {
            // The smallest recording interval whose trace fits beside the meter.
            let room = (cap - meter as f64).max(0.0);
            let per_row = held_trace_bytes(self.width, 1) as f64;
            if room >= per_row {
                let every = (self.rows as f64 * per_row / room).ceil() as u64;
                let every = every.max(1).saturating_mul(self.record_every.max(1));
                advice.push(format!(
                    "record a row every {every} ticks (solver.record_every: {every})"
                ));
            }
            advice.push(
                "stream the trace to trace.csv as it is recorded (solver.stream_trace: true)"
                    .to_string(),
            );
        }
        advice.push("raise solver.max_memory_MB".to_string());
        let rows = if self.streamed {
            format!("{} rows kept of a streamed trace", thinned_rows(self.rows))
        } else {
            format!("{} rows", self.rows)
        };
        let samples = if self.metered_ticks > 0 {
            format!(
                " and {:.1} MB for its shift-quality samples ({} ticks)",
                mb(meter),
                self.metered_ticks
            )
        } else {
            String::new()
        };
        Err(format!(
            "the run would hold {:.1} MB: {:.1} MB for its trace ({rows} of {} numbers){samples}, \
             more than solver.max_memory_MB = {max_MB}: {}",
            mb(self.bytes()),
            mb(self.trace_bytes()),
            self.width,
            advice.join(", or ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_counts_rows_columns_and_ticks_and_never_overflows() {
        assert_eq!(held_trace_bytes(31, 6001), 6001 * (31 * 8 + 2) * 2);
        assert_eq!(held_trace_bytes(usize::MAX, u64::MAX), u64::MAX);
        assert_eq!(meter_bytes(1000), 48_000);
        assert_eq!(thinning(6001), 1);
        assert_eq!(thinned_rows(6001), 6001);
        assert!((19_000..=PLOT_ROWS).contains(&thinned_rows(100_000_001)));
        // The default scene: 6001 rows of 31 numbers, 6000 ticks metered.
        let plan = RecordingPlan {
            width: 31,
            rows: 6001,
            metered_ticks: 6000,
            streamed: false,
            record_every: 1,
        };
        assert!(plan.bytes() < 5_000_000);
        assert_eq!(plan.check(1000.0), Ok(()));
        // 1e7 ticks held: refused, with a recording interval that fits and streaming.
        let long = RecordingPlan {
            rows: 10_000_001,
            metered_ticks: 10_000_000,
            ..plan
        };
        let e = long.check(1000.0).unwrap_err();
        assert!(e.contains("solver.record_every:"), "{e}");
        assert!(e.contains("solver.stream_trace: true"), "{e}");
        // 1e8 ticks: the meter's samples alone are 4.8 GB.
        let huge = RecordingPlan {
            rows: 100_000_001,
            metered_ticks: 100_000_000,
            ..plan
        };
        // The meter alone (4.8 GB) does not fit 1000 MB, streamed or not.
        let streamed = RecordingPlan {
            streamed: true,
            ..huge
        };
        let e = streamed.check(1000.0).unwrap_err();
        assert!(!e.contains("stream_trace"), "{e}");
        assert!(e.contains("shorten the run"), "{e}");
        let e = huge.check(1000.0).unwrap_err();
        assert!(!e.contains("stream_trace"), "{e}");
        assert_eq!(streamed.check(6000.0), Ok(()));
        // Without a vehicle a streamed trace of 1e8 rows holds only its thinned copy.
        let no_meter = RecordingPlan {
            metered_ticks: 0,
            ..streamed
        };
        assert!(no_meter.bytes() < 10_000_000);
        // Without a vehicle, the advised recording interval fits.
        let held = RecordingPlan {
            streamed: false,
            ..no_meter
        };
        let e = held.check(500.0).unwrap_err();
        let every: u64 = e
            .split("solver.record_every: ")
            .nth(1)
            .and_then(|s| s.split(')').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no interval in {e}"));
        let fitted = RecordingPlan {
            rows: held.rows / every + 1,
            record_every: every,
            ..held
        };
        assert_eq!(fitted.check(500.0), Ok(()), "every {every}");
    }
}
