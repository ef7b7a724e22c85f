//! The budgets that keep a run from going on for ever: integration steps over the whole run, and
//! mode changes within a sliding window (Zeno behaviour: events accumulating in time). The
//! budgets of one tick are counted by the stepping loop itself.

use super::Plant;
use super::error::PlantError;
use super::events::PlantEvent;
use crate::network::FrictionId;
use std::collections::VecDeque;

/// The run's step count and the times of its latest mode changes.
#[derive(Debug, Clone, Default)]
pub(super) struct Budgets {
    /// Steps attempted in the run (accepted, rejected, stops at breakpoints).
    attempts: u64,
    /// Times of the latest mode changes, s, at most `zeno_events` + 1 of them.
    recent_events: VecDeque<f64>,
}

impl Plant {
    /// Counts a step against the run's budget.
    pub(super) fn count_attempt(&mut self) -> Result<(), PlantError> {
        self.budgets.attempts += 1;
        if self.budgets.attempts > self.opts.max_steps_total {
            return Err(PlantError::RunBudget {
                time_s: self.t,
                steps: self.opts.max_steps_total,
            });
        }
        Ok(())
    }

    /// Records the mode changes at the current time; more than `zeno_events` of them within
    /// `zeno_window_s` is Zeno behaviour. `element` is the friction element whose event it was
    /// (`None` at a signal's breakpoint).
    pub(super) fn note_events(
        &mut self,
        changed: &[PlantEvent],
        element: Option<FrictionId>,
    ) -> Result<(), PlantError> {
        let recent = &mut self.budgets.recent_events;
        for _ in 0..changed.len() {
            recent.push_back(self.t);
        }
        let window = self.opts.zeno_window_s;
        while let Some(&first) = recent.front() {
            if self.t - first > window {
                recent.pop_front();
            } else {
                break;
            }
        }
        if recent.len() > self.opts.zeno_events {
            return Err(PlantError::Zeno {
                time_s: self.t,
                events: self.opts.zeno_events,
                window_s: window,
                elements: self.involved(changed, element),
            });
        }
        Ok(())
    }

    /// The names of the friction elements whose modes `changed`, or of `element` (the one whose
    /// event it was) when none did, joined for an error message.
    pub(super) fn involved(&self, changed: &[PlantEvent], element: Option<FrictionId>) -> String {
        let mut names: Vec<&str> = changed
            .iter()
            .map(|e| self.net.event_element_name(e.element))
            .collect();
        if names.is_empty()
            && let Some(f) = element.and_then(|i| self.net.frictions.get(i.index()))
        {
            names.push(&f.name);
        }
        names.dedup();
        names.join(", ")
    }
}
