//! Stepping from control tick to control tick: adaptive steps with inputs held and signals
//! evaluated continuously, steps that reach beyond the tick while the inputs stay settled, guard
//! crossings located on the dense output, and the mode resolved at each event.

use super::events::{EventElement, PlantEvent, PlantEventKind};
use super::guards::guards;
use super::rhs::Rhs;
use super::{Plant, PlantError};
use crate::integrate::roots;
use crate::network::{ForceId, FrictionId};
use crate::plant::EvalCtx;

/// Events are located to this in time, s.
const TIME_TOL: f64 = 1e-10;

/// An accepted step that reaches beyond the current tick. While it is pending, the plant's time
/// and state are the step's dense output at the tick, and the step's end waits here.
#[derive(Debug, Clone, Default)]
pub(super) struct StepAhead {
    /// End time of the step, s, while one is pending.
    pub end: Option<f64>,
    /// State at the step's end.
    pub y: Vec<f64>,
    /// Guards at the step's end.
    pub g: Vec<f64>,
    /// The step size to go on with from there, s.
    pub h: f64,
}

/// Whether the inputs stayed what they were over the last tick.
#[derive(Debug, Clone, Default)]
pub(super) struct InputWatch {
    /// [`Channels::revision`](crate::plant::Channels::revision) at the start of the last tick.
    pub seen_revision: u64,
    /// True when this tick started with the inputs of the tick before (no system set a channel,
    /// no force element's tick changed it): only then may a step reach beyond the tick. While
    /// a controller moves its outputs every tick, steps end on the ticks, so that no tick starts
    /// from a dense output that a later input change would make it leave.
    pub settled: bool,
}

impl Plant {
    /// Lets every force element see the inputs at the start of a tick (dead-time buffers), after
    /// systems have set the held inputs for the tick; then re-checks the friction modes, since a
    /// held input may have jumped.
    ///
    /// The slope that the last step left at this time is kept when it is still the slope here: no
    /// system set a channel since ([`Channels::revision`](crate::plant::Channels::revision); the
    /// signals are the same at the same time) and no force element reports that its tick changed
    /// it ([`ForceElement::tick_changed_eval`](crate::plant::ForceElement)). The network itself
    /// (members, couplings, friction laws) does not change during a run; its modes are cached as
    /// well.
    ///
    /// Inside a step that reaches beyond the tick nothing is checked again while no system changed
    /// a channel and no force element's tick changed it: the step checked its guards over its
    /// whole length already. Otherwise the rest of that step is dropped and stepping starts again
    /// from the tick's state.
    pub fn begin_tick(&mut self) -> Result<Vec<PlantEvent>, PlantError> {
        let revision = self.channels.revision();
        let channels_set = revision != self.inputs.seen_revision;
        self.inputs.seen_revision = revision;
        // The inputs at the tick, for the force elements' tick (and the evaluation here).
        for (i, c) in self.channels.iter().enumerate() {
            self.scratch.inputs[i] = c.source_value(self.t);
        }
        for (c, r) in &self.layout.channel_states {
            if let Some(d) = self.channels.dynamics(*c) {
                self.scratch.inputs[c.0] = d.output(&self.y[r.clone()]);
            }
        }
        let n = self.layout.n_members;
        let ctx = EvalCtx {
            t: self.t,
            omega: &self.y[..n],
            inputs: &self.scratch.inputs,
        };
        let mut forces_changed = false;
        for f in self.net.forces.iter_mut() {
            f.on_tick(&ctx);
            forces_changed |= f.tick_changed_eval();
        }
        self.inputs.settled = !channels_set && !forces_changed;
        if self.ahead.end.is_some() {
            // The inputs were just evaluated at an interpolated state without the rest.
            self.slope.fresh = false;
            if self.inputs.settled {
                return Ok(Vec::new());
            }
            self.ahead.end = None;
        }
        // The revision, not the inputs' values, tells: a channel with dynamics shows its state,
        // which does not move when a system sets a new target, though its slope does.
        if !self.inputs.settled {
            self.slope.fresh = false;
        }
        self.solver.invalidate();
        self.check_and_resolve()
    }

    /// Takes the state at `t` from the dense output of the step that reaches beyond the tick.
    fn read_ahead(&mut self, t: f64) {
        self.solver.interpolate(t, &mut self.y);
        self.t = t;
        self.slope.fresh = false;
    }

    /// Moves to the end of the step that reached beyond the last tick, to step on from there.
    fn commit_ahead(&mut self) {
        let Some(end) = self.ahead.end.take() else {
            return;
        };
        self.y.copy_from_slice(&self.ahead.y);
        self.t = end;
        std::mem::swap(&mut self.guards.start, &mut self.ahead.g);
        self.h = self.ahead.h;
        // The solver still holds the slope at the step's end (first same as last); the scratch
        // belongs to an interpolated state.
        self.slope.fresh = false;
    }

    /// Resolves the modes if any element's mode condition is violated at the current state.
    fn check_and_resolve(&mut self) -> Result<Vec<PlantEvent>, PlantError> {
        self.evaluate_here();
        self.fill_guards_start();
        let nf = self.net.frictions.len();
        let mut events = if self.guards.start[..nf].iter().any(|&x| x < 0.0) {
            self.resolve(None)?
        } else {
            Vec::new()
        };
        if !self.layout.guarded.is_empty() {
            self.settle_force_guards(&mut events)?;
        }
        Ok(events)
    }

    /// Calls [`on_guard`](crate::plant::ForceElement::on_guard) for the force elements' guards
    /// that are below zero at the current state (a guard that starts below zero never crosses it),
    /// then resolves the friction modes again if the new torques put one beyond its condition, for
    /// as long as any guard is below zero, at most `max_events_per_tick` times. Expects the guards
    /// at the current state in `guards.start`, and leaves them there.
    fn settle_force_guards(&mut self, events: &mut Vec<PlantEvent>) -> Result<(), PlantError> {
        let nf = self.net.frictions.len();
        for _ in 0..=self.opts.max_events_per_tick {
            let Some(g) = self.guards.start[nf..].iter().position(|&x| x < 0.0) else {
                return Ok(());
            };
            events.extend(self.fire_force_guard(nf + g));
            self.evaluate_here();
            self.fill_guards_start();
            if self.guards.start[..nf].iter().any(|&x| x < 0.0) {
                events.extend(self.resolve(None)?);
            }
        }
        Err(PlantError::Zeno {
            time_s: self.t,
            events: self.opts.max_events_per_tick,
            window_s: 0.0,
            elements: self.involved(events, None),
        })
    }

    /// Lets the force element that owns guard `g` (an index into the guard vector, past the
    /// friction elements' guards) switch its law at the current state; the event it names, if
    /// any. The right-hand side changes, so the slope and the solver's history are dropped.
    fn fire_force_guard(&mut self, g: usize) -> Option<PlantEvent> {
        let (i, local) = self
            .layout
            .guarded
            .iter()
            .find(|(_, r)| r.contains(&g))
            .map(|(i, r)| (*i, g - r.start))?;
        // The inputs at the current state, as the guard saw them.
        self.evaluate_here();
        let n = self.layout.n_members;
        let ctx = EvalCtx {
            t: self.t,
            omega: &self.y[..n],
            inputs: &self.scratch.inputs,
        };
        let state = &self.y[self.layout.force_states[i].clone()];
        let word = self.net.forces[i].on_guard(local, &ctx, state);
        self.slope.fresh = false;
        self.solver.equations_changed();
        self.stats.mode_changes += 1;
        word.map(|w| PlantEvent {
            time_s: self.t,
            kind: PlantEventKind::Force(w),
            element: EventElement::Force(ForceId::new(i)),
            friction_energy_j: self.friction_energy(),
        })
    }

    /// Guard values at the current state into `guards.start`.
    pub(super) fn fill_guards_start(&mut self) {
        guards(
            &self.net,
            &self.layout,
            &self.modes,
            self.t,
            &self.y,
            &self.scratch,
            &mut self.guards.start,
        );
    }

    /// Integrates from the current time to `t_end` (the end of the tick); inputs held, signals
    /// evaluated continuously; events located and the mode resolved at each.
    pub fn step_to(&mut self, t_end: f64) -> Result<Vec<PlantEvent>, PlantError> {
        let mut events = Vec::new();
        let mut steps = 0usize;
        let mut mode_changes = 0usize;
        let t_start = self.t;
        let n = self.layout.n_members;
        match self.ahead.end {
            Some(t1) if t_end < t1 => {
                // The whole tick lies inside the step taken already.
                self.read_ahead(t_end);
                self.check_finite()?;
                return Ok(events);
            }
            Some(_) => {
                self.commit_ahead();
                self.check_finite()?;
            }
            None => self.start_steps(),
        }
        while self.t < t_end {
            let mut stop = t_end;
            let mut cap = f64::INFINITY;
            let next_breakpoint = self.channels.next_breakpoint(self.t);
            if let Some(b) = next_breakpoint
                && b <= t_end
            {
                stop = b;
                cap = b - 1e-12 * b.abs().max(1.0);
            }
            let wanted = self.h.min(self.opts.max_step_s);
            // Room for a step beyond the tick: up to just before the next breakpoint.
            let room = next_breakpoint.map_or(f64::INFINITY, |b| (b - self.t) * (1.0 - 1e-9));
            let h = if self.inputs.settled
                && stop == t_end
                && wanted > t_end - self.t
                && room > t_end - self.t
            {
                wanted.min(room)
            } else {
                let h = wanted.min(stop - self.t);
                // Do not leave a sliver before the stop.
                if stop - self.t - h < 1e-12 * stop.abs().max(1.0) {
                    stop - self.t
                } else {
                    h
                }
            };
            let beyond = self.t + h > t_end;
            // Every pass counts against the budgets, stops at breakpoints too, so that no loop
            // of them can hang a run.
            steps += 1;
            if steps > self.opts.max_steps_per_tick {
                return Err(PlantError::StepBudget {
                    time_s: self.t,
                    steps: self.opts.max_steps_per_tick,
                });
            }
            self.count_attempt()?;
            if h <= 1e-14 * self.t.abs().max(1.0) {
                if stop - self.t <= 1e-12 * stop.abs().max(1.0) {
                    self.t = stop;
                    if stop < t_end {
                        let changed = self.at_breakpoint()?;
                        self.note_events(&changed, None)?;
                        events.extend(changed);
                    }
                    continue;
                }
                return Err(PlantError::StepUnderflow {
                    time_s: self.t,
                    mode: self.mode_name(),
                });
            }
            let outcome = {
                let rhs = Rhs::new(&self.net, &self.channels, &self.layout, &self.modes, cap);
                let scratch = &mut self.scratch;
                let mut f = |t: f64, y: &[f64], dy: &mut [f64]| rhs.eval(scratch, t, y, dy);
                self.solver.attempt(&mut f, self.t, &self.y, h)
            };
            self.slope.fresh = false;
            if outcome.error.is_infinite() {
                // No step size helps when the slope here is not finite already: a force
                // element's torque (or a state's rate) is NaN or infinite at this state.
                self.check_slope()?;
            }
            if outcome.error > 1.0 {
                self.stats.rejected += 1;
                self.h = outcome.next_h;
                continue;
            }
            // The scratch now holds inputs and torques at the step's end (its last stage).
            let mut g_end = std::mem::take(&mut self.guards.end);
            guards(
                &self.net,
                &self.layout,
                &self.modes,
                self.t + h,
                self.solver.y_new(),
                &self.scratch,
                &mut g_end,
            );
            self.solver.accept(&self.y);
            self.stats.steps += 1;
            // A guard crosses when it goes from ≥ 0 at the step's start to < 0 at its end.
            let crossed = |g0: f64, g1: f64| g0 >= 0.0 && g1 < 0.0;
            let any_crossing = self
                .guards
                .start
                .iter()
                .zip(&g_end)
                .any(|(&a, &b)| crossed(a, b));
            if !any_crossing && beyond {
                // Keep the step's end for the ticks it covers; this tick ends inside it.
                self.ahead.y.copy_from_slice(self.solver.y_new());
                std::mem::swap(&mut self.ahead.g, &mut g_end);
                self.guards.end = g_end;
                self.ahead.h = outcome.next_h;
                self.ahead.end = Some(self.t + h);
                self.read_ahead(t_end);
                self.check_finite()?;
                return Ok(events);
            }
            if !any_crossing {
                self.y.copy_from_slice(self.solver.y_new());
                self.t += h;
                self.h = outcome.next_h;
                self.check_finite()?;
                // First same as last: the final stage is the slope at the new state.
                self.slope.values.copy_from_slice(self.solver.last_slope());
                self.scratch.accel.copy_from_slice(&self.slope.values[..n]);
                self.slope.fresh = cap.is_infinite();
                std::mem::swap(&mut self.guards.start, &mut g_end);
                self.guards.end = g_end;
                if self.t >= stop && stop < t_end {
                    self.t = stop;
                    let changed = self.at_breakpoint()?;
                    self.note_events(&changed, None)?;
                    events.extend(changed);
                }
                continue;
            }
            // Locate the earliest crossing on the dense output.
            let (t0, _) = self.solver.last_step();
            let t1 = t0 + h;
            let mut first = (t1, 0usize);
            for (i, &gi1) in g_end.iter().enumerate() {
                let gi0 = self.guards.start[i];
                if !crossed(gi0, gi1) {
                    continue;
                }
                // The right end of the bracket: the crossing has just happened there, so the new
                // mode's conditions hold (an engagement is positive, a slip has reached zero).
                let (_, root) =
                    roots::locate(|t| self.guard_at(t, i, cap), t0, gi0, t1, gi1, TIME_TOL);
                if root < first.0 {
                    first = (root, i);
                }
            }
            self.guards.end = g_end;
            let (t_event, element) = first;
            if t_event > t_end {
                // The event lies beyond this tick: end the tick on the dense output and find the
                // event again from there (a system may change the inputs first).
                self.read_ahead(t_end);
                self.solver.invalidate();
                self.h = outcome.next_h.min(h);
                self.check_finite()?;
                return Ok(events);
            }
            let mut y_event = std::mem::take(&mut self.y_tmp);
            self.solver.interpolate(t_event, &mut y_event);
            self.y.copy_from_slice(&y_event);
            self.y_tmp = y_event;
            self.t = t_event;
            self.slope.fresh = false;
            self.check_finite()?;
            let (changed, element) = if element < self.net.frictions.len() {
                let element = FrictionId::new(element);
                let mut changed = self.resolve(Some(element))?;
                if !self.layout.guarded.is_empty() {
                    // A new lock moves the speeds, and with them a force element's guards.
                    self.settle_force_guards(&mut changed)?;
                }
                (changed, Some(element))
            } else {
                // A force element's guard: its law changes form here, which may put a friction
                // element beyond its mode's condition.
                let mut changed: Vec<PlantEvent> =
                    self.fire_force_guard(element).into_iter().collect();
                changed.extend(self.check_and_resolve()?);
                (changed, None)
            };
            mode_changes += changed.len().max(1);
            if mode_changes > self.opts.max_events_per_tick {
                return Err(PlantError::Zeno {
                    time_s: self.t,
                    events: self.opts.max_events_per_tick,
                    window_s: t_end - t_start,
                    elements: self.involved(&changed, element),
                });
            }
            self.note_events(&changed, element)?;
            events.extend(changed);
            self.h = outcome.next_h.min(h).max(1e-9);
            self.start_steps();
        }
        if self.t != t_end {
            // The last evaluation belongs to a time a rounding error away.
            self.slope.fresh = false;
        }
        self.t = t_end;
        Ok(events)
    }

    /// Prepares stepping from the current state: its slope (reused as the first stage) and guards.
    fn start_steps(&mut self) {
        self.evaluate_here();
        self.solver.set_first_slope(&self.slope.values);
        self.fill_guards_start();
    }

    /// At a signal's jump: the inputs change, so the mode is checked again and stepping restarts.
    fn at_breakpoint(&mut self) -> Result<Vec<PlantEvent>, PlantError> {
        self.slope.fresh = false;
        self.solver.invalidate();
        let events = self.check_and_resolve()?;
        self.start_steps();
        Ok(events)
    }

    /// Guard `i` at time `t` inside the last accepted step.
    fn guard_at(&mut self, t: f64, i: usize, cap: f64) -> f64 {
        let mut y = std::mem::take(&mut self.y_tmp);
        self.solver.interpolate(t, &mut y);
        let mut dy = std::mem::take(&mut self.slope.values);
        let rhs = Rhs::new(&self.net, &self.channels, &self.layout, &self.modes, cap);
        rhs.eval(&mut self.scratch, t, &y, &mut dy);
        guards(
            &self.net,
            &self.layout,
            &self.modes,
            t,
            &y,
            &self.scratch,
            &mut self.guards.end,
        );
        let value = self.guards.end[i];
        self.y_tmp = y;
        self.slope.values = dy;
        self.slope.fresh = false;
        value
    }
}
