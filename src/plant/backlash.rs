//! Elastic backlash: a dead band of total width `b` in series with a spring and a damper, with
//! the torque law of Modelica's `Modelica.Mechanics.Rotational.Components.ElastoBacklash` (MSL
//! 4.x, `Modelica/Mechanics/Rotational/Components/ElastoBacklash.mo`), the form it has after
//! initialisation.
//!
//! With twist `φ = θ_a − r·θ_b` (rad; Modelica's `phi_rel` when member `a` is on its `flange_b`),
//! twist rate `φ̇ = ω_a − r·ω_b` (rad/s), half-lash `h = b/2`, spring torque `τ_c` and damper
//! torque `τ_d = d·φ̇` (N·m), the torque `T` (on `b` as `r·T`, against `a`) is
//!
//! - `|φ| ≤ h` (in the band, free): `T = 0`;
//! - `φ > h` (contact forward): `τ_c = c·(φ − h)`, and `T = 0` if `τ_c + τ_d ≤ 0`, else
//!   `T = τ_c + min(τ_c, τ_d)`;
//! - `φ < −h` (contact backward): `τ_c = c·(φ + h)`, and `T = 0` if `τ_c + τ_d ≥ 0`, else
//!   `T = τ_c + max(τ_c, τ_d)`.
//!
//! So the damping never pulls the flanges together (`T` has the sign of the contact or is 0),
//! and at the start of a contact it is capped by the spring torque, which makes `T` continuous
//! there: `|T − τ_c| ≤ |τ_c|`. Modelica generates events only at the band's edges (the two
//! inner switches are under `noEvent`); here all the kinks of the law are guards: the edges
//! (contact, separation) and, in contact, where the damper torque meets the spring torque
//! (`damping_capped`, `damping_linear`) and where the torque would pull (`unloaded`). Between
//! events `eval` keeps the form of the current contact state, extended smoothly beyond its
//! guards, so that each crossing is located where the exact solution has it.
//!
//! Energy: the spring's energy `½·c·(φ ∓ h)²` in contact is stored energy; the loss is
//! `(T − τ_c)·φ̇` (the damper's power `min(τ_c, τ_d)·φ̇`, or while unloaded the spring energy that
//! is let go, `−τ_c·φ̇ ≥ 0`). Modelica's `lossPower` is 0 while unloaded: it does not count the
//! spring's energy as stored.

mod kind;
pub use kind::ElastoBacklashSpec;

use super::force::{EvalCtx, ForceElement, Power};

/// Where the twist is: in the band, or in contact at one of its edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// `φ < −b/2`: in contact at the lower edge.
    Backward,
    /// `|φ| ≤ b/2`: no torque.
    Free,
    /// `φ > b/2`: in contact at the upper edge.
    Forward,
}

impl Contact {
    /// −1, 0 or 1 (the trace's `_contact` column).
    pub fn sign(self) -> f64 {
        match self {
            Contact::Backward => -1.0,
            Contact::Free => 0.0,
            Contact::Forward => 1.0,
        }
    }
}

/// The form of the torque while in contact, in terms of the spring and damper torques in the
/// contact's direction (`τ_c' = s·τ_c ≥ 0`, `τ_d' = s·τ_d`, with `s` the contact's sign).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactLaw {
    /// `τ_d' ≥ τ_c'`: the damper torque is capped by the spring torque, `T = 2·τ_c`.
    Capped,
    /// `−τ_c' < τ_d' < τ_c'`: the linear spring-damper, `T = τ_c + τ_d`.
    Linear,
    /// `τ_c' + τ_d' ≤ 0`: the torque would pull, `T = 0`.
    Unloaded,
}

impl ContactLaw {
    /// The form that holds for spring and damper torques `tc`, `td` in the contact's direction.
    fn of(tc: f64, td: f64) -> ContactLaw {
        if td >= tc {
            ContactLaw::Capped
        } else if tc + td <= 0.0 {
            ContactLaw::Unloaded
        } else {
            ContactLaw::Linear
        }
    }
}

/// An elastic backlash between members `a` and `b` (Modelica's `ElastoBacklash`; see the module
/// doc for its law). The ratio `r` lets the far end sit behind a gear, as for
/// [`ElasticShaft`](super::shaft::ElasticShaft). Its one state is the twist `φ`, rad.
#[derive(Debug, Clone)]
pub struct ElastoBacklash {
    /// Part name.
    pub name: String,
    /// Near member (`φ` grows with its angle).
    pub a: usize,
    /// Far member.
    pub b: usize,
    /// Ratio between the twist rate and the far member's speed (1 for a plain shaft).
    pub ratio: f64,
    /// Stiffness c, N·m/rad (> 0).
    pub stiffness: f64,
    /// Damping d, N·m·s/rad (≥ 0).
    pub damping: f64,
    /// Total backlash b, rad (> 0): the band is `−b/2 ≤ φ ≤ b/2`.
    pub lash: f64,
    /// Twist at the start, rad.
    pub initial_twist_rad: f64,
    /// Where the twist is now (set from the state at the start, switched at the guards).
    pub contact: Contact,
    /// The form of the contact torque now (meaningless while free).
    pub law: ContactLaw,
}

impl ElastoBacklash {
    /// A backlash in the band with no twist; the contact state is set from the initial state
    /// when the plant starts.
    pub fn new(
        name: impl Into<String>,
        (a, b, ratio): (usize, usize, f64),
        stiffness: f64,
        damping: f64,
        lash: f64,
        initial_twist_rad: f64,
    ) -> ElastoBacklash {
        ElastoBacklash {
            name: name.into(),
            a,
            b,
            ratio,
            stiffness,
            damping,
            lash,
            initial_twist_rad,
            contact: Contact::Free,
            law: ContactLaw::Linear,
        }
    }

    /// Twist rate `φ̇ = ω_a − r·ω_b`, rad/s.
    #[inline]
    fn twist_rate(&self, omega: &[f64]) -> f64 {
        omega[self.a] - self.ratio * omega[self.b]
    }

    /// The contact's sign `s` and the spring and damper torques in its direction, `τ_c' =
    /// s·c·(φ − s·b/2)` and `τ_d' = s·d·φ̇`, N·m (all 0 while free).
    #[inline]
    fn directed(&self, phi: f64, phi_dot: f64) -> (f64, f64, f64) {
        let s = self.contact.sign();
        if s == 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let tc = s * self.stiffness * (phi - s * 0.5 * self.lash);
        (s, tc, s * self.damping * phi_dot)
    }

    /// The torque `T` and the spring torque `τ_c` at twist `phi` and twist rate `phi_dot` in the
    /// current contact state and law, N·m.
    #[inline]
    pub fn torques(&self, phi: f64, phi_dot: f64) -> (f64, f64) {
        let (s, tc, td) = self.directed(phi, phi_dot);
        let t = match self.law {
            _ if s == 0.0 => 0.0,
            ContactLaw::Capped => 2.0 * tc,
            ContactLaw::Linear => tc + td,
            ContactLaw::Unloaded => 0.0,
        };
        (s * t, s * tc)
    }

    /// The contact state and law that hold at twist `phi` and twist rate `phi_dot`, as Modelica
    /// tests them (`φ > b/2` is contact).
    fn classify(&mut self, phi: f64, phi_dot: f64) {
        let h = 0.5 * self.lash;
        self.contact = if phi > h {
            Contact::Forward
        } else if phi < -h {
            Contact::Backward
        } else {
            Contact::Free
        };
        let (_, tc, td) = self.directed(phi, phi_dot);
        self.law = ContactLaw::of(tc, td);
    }
}

impl ForceElement for ElastoBacklash {
    fn name(&self) -> &str {
        &self.name
    }

    fn tick_changed_eval(&self) -> bool {
        false
    }

    fn members(&self) -> Vec<usize> {
        vec![self.a, self.b]
    }

    fn state_names(&self) -> Vec<String> {
        vec![format!("{}_twist_rad", self.name)]
    }

    fn initial_state(&self, _ctx: &EvalCtx, out: &mut [f64]) {
        out[0] = self.initial_twist_rad;
    }

    #[inline]
    fn eval(&self, ctx: &EvalCtx, state: &[f64], tau: &mut [f64], dstate: &mut [f64]) -> Power {
        let phi_dot = self.twist_rate(ctx.omega);
        let (t, tc) = self.torques(state[0], phi_dot);
        dstate[0] = phi_dot;
        tau[self.a] -= t;
        tau[self.b] += self.ratio * t;
        Power {
            source_w: 0.0,
            loss_w: (t - tc) * phi_dot,
        }
    }

    fn stored_energy(&self, state: &[f64]) -> f64 {
        let s = self.contact.sign();
        let stretch = state[0] - s * 0.5 * self.lash;
        if s == 0.0 {
            0.0
        } else {
            0.5 * self.stiffness * stretch * stretch
        }
    }

    /// Two guards. Free: `b/2 − φ` (contact forward) and `φ + b/2` (contact backward). In
    /// contact with sign `s`: `s·φ − b/2` (separation), and for the law, with `u = τ_d' − τ_c'`,
    /// `v = τ_d' + τ_c'`: capped `u`, linear `min(−u, v)`, unloaded `−v`.
    fn guard_count(&self) -> usize {
        2
    }

    fn guards(&self, ctx: &EvalCtx, state: &[f64], out: &mut [f64]) {
        let phi = state[0];
        let h = 0.5 * self.lash;
        let (s, tc, td) = self.directed(phi, self.twist_rate(ctx.omega));
        if s == 0.0 {
            out[0] = h - phi;
            out[1] = phi + h;
            return;
        }
        out[0] = s * phi - h;
        let (u, v) = (td - tc, td + tc);
        out[1] = match self.law {
            ContactLaw::Capped => u,
            ContactLaw::Linear => (-u).min(v),
            ContactLaw::Unloaded => -v,
        };
    }

    fn init_guards(&mut self, ctx: &EvalCtx, state: &[f64]) {
        let phi_dot = self.twist_rate(ctx.omega);
        self.classify(state[0], phi_dot);
    }

    fn on_guard(&mut self, index: usize, ctx: &EvalCtx, state: &[f64]) -> Option<&'static str> {
        let phi = state[0];
        let phi_dot = self.twist_rate(ctx.omega);
        let word = match (self.contact, index) {
            (Contact::Free, 0) => {
                self.contact = Contact::Forward;
                "contact_forward"
            }
            (Contact::Free, _) => {
                self.contact = Contact::Backward;
                "contact_backward"
            }
            (_, 0) => {
                self.contact = Contact::Free;
                return Some("separation");
            }
            (_, _) => {
                let (_, tc, td) = self.directed(phi, phi_dot);
                self.law = match self.law {
                    ContactLaw::Capped | ContactLaw::Unloaded => ContactLaw::Linear,
                    ContactLaw::Linear if td + tc < 0.0 => ContactLaw::Unloaded,
                    ContactLaw::Linear => ContactLaw::Capped,
                };
                return Some(match self.law {
                    ContactLaw::Capped => "damping_capped",
                    ContactLaw::Linear => "damping_linear",
                    ContactLaw::Unloaded => "unloaded",
                });
            }
        };
        // Entering contact: the law from the torques at the edge.
        let (_, tc, td) = self.directed(phi, phi_dot);
        self.law = ContactLaw::of(tc, td);
        Some(word)
    }

    fn output_names(&self) -> Vec<String> {
        let n = &self.name;
        vec![
            format!("{n}_phi_rel_rad"),
            format!("{n}_w_rel_rad_s"),
            format!("{n}_torque_Nm"),
            format!("{n}_contact"),
        ]
    }

    fn observe(&self, ctx: &EvalCtx, state: &[f64], out: &mut [f64]) {
        let phi_dot = self.twist_rate(ctx.omega);
        out[0] = state[0];
        out[1] = phi_dot;
        out[2] = self.torques(state[0], phi_dot).0;
        out[3] = self.contact.sign();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lash() -> ElastoBacklash {
        ElastoBacklash::new("lash", (0, 1, 1.0), 20e3, 50.0, 0.1, 0.0)
    }

    /// Modelica's law, written as the MSL writes it (`phi_diff = φ`), for comparison.
    fn modelica(c: f64, d: f64, b: f64, phi: f64, w: f64) -> f64 {
        let (bmax, bmin) = (b / 2.0, -b / 2.0);
        let tau_c = if phi > bmax {
            c * (phi - bmax)
        } else if phi < bmin {
            c * (phi - bmin)
        } else {
            0.0
        };
        let tau_d = d * w;
        if phi > bmax {
            if tau_c + tau_d <= 0.0 {
                0.0
            } else {
                tau_c + tau_c.min(tau_d)
            }
        } else if phi < bmin {
            if tau_c + tau_d >= 0.0 {
                0.0
            } else {
                tau_c + tau_c.max(tau_d)
            }
        } else {
            0.0
        }
    }

    #[test]
    fn the_classified_law_is_modelicas() {
        let mut l = lash();
        for phi in [-0.3, -0.06, -0.05, -0.01, 0.0, 0.04, 0.05, 0.051, 0.2] {
            for w in [-20.0, -3.0, -0.1, 0.0, 0.1, 0.5, 3.0, 20.0] {
                l.classify(phi, w);
                let (t, _) = l.torques(phi, w);
                let want = modelica(l.stiffness, l.damping, l.lash, phi, w);
                assert!(
                    (t - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "{phi} {w}: {t} {want}"
                );
            }
        }
    }

    #[test]
    fn guards_are_non_negative_where_classified_and_the_power_balances() {
        let mut l = lash();
        for phi in [-0.3, -0.06, -0.01, 0.0, 0.04, 0.051, 0.2] {
            for w in [-20.0, -3.0, -0.1, 0.0, 0.1, 3.0, 20.0] {
                l.classify(phi, w);
                let omega = [w, 0.0];
                let ctx = EvalCtx {
                    t: 0.0,
                    omega: &omega,
                    inputs: &[],
                };
                let mut g = [0.0; 2];
                l.guards(&ctx, &[phi], &mut g);
                assert!(g.iter().all(|&x| x >= 0.0), "{phi} {w}: {g:?} {:?}", l.law);
                // Σ τ·ω + dE/dt = −loss, with dE/dt from a central difference along φ̇.
                let mut tau = [0.0; 2];
                let mut dstate = [0.0];
                let p = l.eval(&ctx, &[phi], &mut tau, &mut dstate);
                let eps = 1e-7;
                let de = (l.stored_energy(&[phi + eps * w]) - l.stored_energy(&[phi - eps * w]))
                    / (2.0 * eps);
                let lhs = tau[0] * w + de;
                assert!(
                    (lhs + p.loss_w).abs() < 1e-5 * (1.0 + p.loss_w.abs()),
                    "{phi} {w}"
                );
                assert!(p.loss_w >= 0.0, "{phi} {w}: {}", p.loss_w);
            }
        }
    }

    #[test]
    fn a_contact_goes_capped_linear_unloaded_and_separates() {
        let mut l = lash();
        let h = 0.05;
        let at = |l: &mut ElastoBacklash, phi: f64, w: f64, index: usize| {
            let omega = [w, 0.0];
            let ctx = EvalCtx {
                t: 0.0,
                omega: &omega,
                inputs: &[],
            };
            l.on_guard(index, &ctx, &[phi])
        };
        l.classify(0.0, 1.0);
        assert_eq!(l.contact, Contact::Free);
        assert_eq!(at(&mut l, h + 1e-12, 1.0, 0), Some("contact_forward"));
        assert_eq!((l.contact, l.law), (Contact::Forward, ContactLaw::Capped));
        // τ_d = 50 N·m meets τ_c = 20e3·(φ − h) at φ − h = 2.5 mm.
        assert_eq!(at(&mut l, h + 0.0025, 0.999, 1), Some("damping_linear"));
        assert_eq!(at(&mut l, h + 0.001, -0.41, 1), Some("unloaded"));
        assert_eq!(at(&mut l, h - 1e-12, -0.5, 0), Some("separation"));
        assert_eq!(l.contact, Contact::Free);
        assert_eq!(at(&mut l, -h - 1e-12, -1.0, 1), Some("contact_backward"));
        assert_eq!((l.contact, l.law), (Contact::Backward, ContactLaw::Capped));
    }
}
