//! The torque law of a band brake: a flexible band wrapped around a drum, anchored to the case at
//! one end and pulled tight at the other by a hydraulic servo.
//!
//! # The law and its sources
//!
//! Along a band that slides (or is about to slide) on its drum, the tension grows in the direction
//! the drum drags it, by the capstan (Euler–Eytelwein) relation between the tight-end tension P1
//! and the slack-end tension P2 over the wrap angle φ:
//!
//! ```text
//! P1 / P2 = e^(f·φ),        T = (P1 − P2) · D/2
//! ```
//!
//! (Budynas & Nisbett, *Shigley's Mechanical Engineering Design*, 9th ed., §16-4 "Band-Type
//! Clutches and Brakes", Fig. 16-13; the same two relations are the MathWorks Simscape Driveline
//! *Band Brake* block's, `F_TB / F_A = e^(μφ)` and `T = (F_TB − F_A) · r_D`, with the actuating
//! force `F_A` on the slack branch: <https://www.mathworks.com/help/sdl/ref/bandbrake.html>.)
//!
//! A transmission band's servo pushes its apply end with `F = A_servo · max(P − P_return, 0)`,
//! `P_return` the pressure that balances the servo's return spring. Which end is tight depends
//! on the direction in which the drum turns (or, locked, is pushed) relative to the band:
//! - **energising**: the drum drags the band from the apply end towards the anchor. The anchor
//!   end is tight, the servo holds the slack end: `P2 = F`, `P1 = F·e^(μθ)`, and
//!   `T = F·r·(e^(μθ) − 1)`. The friction itself pulls the band tighter (the servo action).
//! - **de-energising**: the other way. The servo holds the tight end: `P1 = F`,
//!   `P2 = F·e^(−μθ)`, and `T = F·r·(1 − e^(−μθ))`.
//!
//! The ratio of the two is `e^(μθ)` exactly, for the static capacity (μ_static) and for the
//! sliding torque (the sliding μ at the slip) alike. With `T_apply = F·r` both are
//! `T_apply · g(μ)`, `g` the *servo factor* of the direction ([`BandBrakeLaw::servo_factor`]).
//!
//! Assumed, as in both sources: the band is thin and massless (no centrifugal tension), μ is the
//! same along the wrap, the servo pushes the band end tangentially without a lever, and the return
//! spring's force is constant over the servo's short stroke (a constant `P_return`).

use shiftlab::plant::{ChannelId, Direction, FrictionLaw};
use std::any::Any;

/// A hydraulically applied band brake on a drum (member a of its friction element; b is the
/// case). Torques in N·m, pressures in Pa, slip speeds in rad/s.
#[derive(Debug, Clone, PartialEq)]
pub struct BandBrakeLaw {
    /// Servo piston area A_servo, m².
    pub servo_area_m2: f64,
    /// Drum radius r (at the lining), m.
    pub drum_radius_m: f64,
    /// Wrap angle θ over which the band's tension builds, rad.
    pub wrap_angle_rad: f64,
    /// Friction coefficient of the locked band (its static capacity).
    pub mu_static: f64,
    /// Sliding friction coefficient at zero slip.
    pub mu_kinetic: f64,
    /// Slope of the sliding μ over slip speed, s/rad (the wet clutch's μ2, thesis eq. 3.30).
    pub mu_kinetic_slope_s_per_rad: f64,
    /// Cap on the sliding μ (infinite for none).
    pub mu_kinetic_max: f64,
    /// Pressure that balances the servo's return spring, Pa: the band carries nothing below it.
    pub return_pressure_pa: f64,
    /// The direction of slip (and of carried torque) in which the drum drags the band towards its
    /// anchor: the band's self-energising direction.
    pub energising: Direction,
    /// Servo apply-pressure channel, Pa.
    pub pressure: ChannelId,
}

impl BandBrakeLaw {
    /// Apply torque per pascal above the return pressure, `A_servo · r`, m³.
    #[inline]
    pub fn apply_torque_per_pa(&self) -> f64 {
        self.servo_area_m2 * self.drum_radius_m
    }

    /// Apply torque `T_apply = A_servo · r · max(P − P_return, 0)`, N·m: the servo force times
    /// the drum radius.
    #[inline]
    pub fn apply_torque(&self, inputs: &[f64]) -> f64 {
        self.apply_torque_per_pa() * self.engagement(inputs).max(0.0)
    }

    /// Servo factor `g = T / T_apply` in `direction` with friction coefficient `mu`:
    /// `e^(μθ) − 1` energising, `1 − e^(−μθ)` de-energising (both through `exp_m1`, exact to
    /// the last bits also for small μθ).
    #[inline]
    pub fn servo_factor(&self, direction: Direction, mu: f64) -> f64 {
        let x = mu * self.wrap_angle_rad;
        if direction == self.energising {
            x.exp_m1()
        } else {
            -(-x).exp_m1()
        }
    }

    /// Sliding friction coefficient at slip speed `slip_abs` (rad/s):
    /// `min(μ_kinetic + slope · |slip|, μ_kinetic_max)`.
    #[inline]
    pub fn mu_sliding(&self, slip_abs: f64) -> f64 {
        (self.mu_kinetic + self.mu_kinetic_slope_s_per_rad * slip_abs).min(self.mu_kinetic_max)
    }

    /// Ratio of the energising to the de-energising static capacity, `e^(μ_static · θ)`.
    pub fn direction_ratio(&self) -> f64 {
        (self.mu_static * self.wrap_angle_rad).exp()
    }
}

impl FrictionLaw for BandBrakeLaw {
    /// `P − P_return`: positive once the servo has overcome its return spring.
    #[inline]
    fn engagement(&self, inputs: &[f64]) -> f64 {
        inputs[self.pressure.0] - self.return_pressure_pa
    }

    /// `T_apply · g(direction, μ(slip))`.
    #[inline]
    fn kinetic_torque(&self, direction: Direction, slip_abs: f64, inputs: &[f64]) -> f64 {
        self.apply_torque(inputs) * self.servo_factor(direction, self.mu_sliding(slip_abs))
    }

    /// `T_apply · g(direction, μ_static)`.
    #[inline]
    fn static_capacity(&self, direction: Direction, inputs: &[f64]) -> f64 {
        self.apply_torque(inputs) * self.servo_factor(direction, self.mu_static)
    }

    fn channel(&self) -> Option<ChannelId> {
        Some(self.pressure)
    }

    /// `P_return + T / (A_servo · r · g)`, with `g` the direction's servo factor at μ_static (a
    /// capacity) or at the sliding μ of the slip (a sliding torque).
    fn command_for_torque(
        &self,
        direction: Direction,
        torque: f64,
        slip_abs: Option<f64>,
    ) -> Option<f64> {
        let mu = slip_abs.map_or(self.mu_static, |s| self.mu_sliding(s));
        let per_pa = self.apply_torque_per_pa() * self.servo_factor(direction, mu);
        Some(self.return_pressure_pa + torque / per_pa)
    }

    fn clone_box(&self) -> Box<dyn FrictionLaw> {
        Box::new(self.clone())
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Direction::{Backward, Forward};

    /// A band with round numbers: A·r = 1e-3 m³, θ = 5 rad, μ_static 0.12, sliding μ 0.1 rising
    /// by 1e-3 per rad/s to 0.13, return pressure 50 kPa, energising backward.
    fn band() -> BandBrakeLaw {
        BandBrakeLaw {
            servo_area_m2: 0.01,
            drum_radius_m: 0.1,
            wrap_angle_rad: 5.0,
            mu_static: 0.12,
            mu_kinetic: 0.1,
            mu_kinetic_slope_s_per_rad: 1e-3,
            mu_kinetic_max: 0.13,
            return_pressure_pa: 50e3,
            energising: Backward,
            pressure: ChannelId(0),
        }
    }

    #[test]
    fn capacities_follow_the_capstan_relation_per_direction() {
        let law = band();
        let p = [1.05e6];
        // T_apply = 1e-3 m³ · 1e6 Pa = 1000 N·m; μθ = 0.6.
        let energising = 1000.0 * (0.6_f64.exp() - 1.0);
        let de_energising = 1000.0 * (1.0 - (-0.6_f64).exp());
        let cap_b = law.static_capacity(Backward, &p);
        let cap_f = law.static_capacity(Forward, &p);
        assert!((cap_b - energising).abs() < 1e-9, "{cap_b} vs {energising}");
        assert!(
            (cap_f - de_energising).abs() < 1e-9,
            "{cap_f} vs {de_energising}"
        );
        // Below the return pressure the band carries nothing.
        assert_eq!(law.static_capacity(Backward, &[40e3]), 0.0);
        assert_eq!(law.kinetic_torque(Forward, 3.0, &[50e3]), 0.0);
        assert!(law.engagement(&[40e3]) < 0.0 && law.engagement(&[60e3]) > 0.0);
    }

    #[test]
    fn the_sliding_mu_rises_with_slip_and_is_capped() {
        let law = band();
        let p = [1.05e6];
        // μ = 0.1 + 1e-3 · 20 = 0.12 at 20 rad/s; capped at 0.13 from 30 rad/s.
        let at_20 = 1000.0 * (0.12_f64 * 5.0).exp_m1();
        assert!((law.kinetic_torque(Backward, 20.0, &p) - at_20).abs() < 1e-9);
        let capped = 1000.0 * -(-0.13_f64 * 5.0).exp_m1();
        assert!((law.kinetic_torque(Forward, 500.0, &p) - capped).abs() < 1e-9);
    }

    #[test]
    fn the_inverse_gives_back_the_torque_in_each_direction() {
        let law = band();
        for d in Direction::BOTH {
            for t in [1.0, 250.0, 1800.0] {
                let p = law.command_for_torque(d, t, None).unwrap();
                let back = law.static_capacity(d, &[p]);
                assert!((back - t).abs() <= 1e-12 * t, "{d:?} {t}: {back}");
                let p = law.command_for_torque(d, t, Some(12.0)).unwrap();
                let back = law.kinetic_torque(d, 12.0, &[p]);
                assert!((back - t).abs() <= 1e-12 * t, "{d:?} {t}: {back}");
            }
            assert_eq!(law.command_for_torque(d, 0.0, None), Some(50e3));
        }
        assert_eq!(law.channel(), Some(ChannelId(0)));
        assert!(!law.is_one_way() && !law.has_free_torque());
    }
}
