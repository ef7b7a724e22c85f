//! Friction elements: wet clutches and brakes (thesis eqs 3.29–3.30), dry clutches with a
//! normalised engagement force (as in the Modelica clutch), and one-way (sprag) clutches.
//!
//! These are hybrid parts. Their mode (locked, slipping forward or backward, free) is owned by the
//! network; here live only the torque laws the mode logic asks for.

use super::channels::ChannelId;

/// The torque law of a friction element. Slip is `ω_a − ω_b` (eq. 3.31 for clutch 2).
#[derive(Debug, Clone, PartialEq)]
pub enum FrictionLaw {
    /// Wet multi-plate clutch or brake: `T = AR · μ(slip) · max(P − P_kiss, 0)` with
    /// `μ = min(μ1 + μ2·|slip|, μ_max)` while slipping (eqs 3.29–3.30) and `μ_static` for the
    /// capacity of the locked state.
    Wet {
        /// Piston area × mean radius × number of faces, m³.
        area_radius_faces_m3: f64,
        /// Friction coefficient at zero slip μ1.
        mu1: f64,
        /// Slope of μ over slip speed μ2, s/rad.
        mu2_s_per_rad: f64,
        /// Cap on the sliding μ.
        mu_max: f64,
        /// Static μ of the locked state.
        mu_static: f64,
        /// Pressure at which the plates touch (return spring), Pa.
        kiss_pressure_pa: f64,
        /// Apply-pressure channel, Pa.
        pressure: ChannelId,
    },
    /// Clutch with a normalised engagement force f (Modelica's `Clutch`):
    /// sliding torque `μ · r_geo · f_max · f`, break-away torque `peak` times that; free for f ≤ 0.
    Normalised {
        /// Sliding friction coefficient.
        mu: f64,
        /// Ratio of break-away to sliding torque.
        peak: f64,
        /// Geometry factor (effective radius × faces), m.
        geometry_m: f64,
        /// Normal force at f = 1, N.
        normal_force_max_n: f64,
        /// Engagement channel f (normally 0..1).
        engagement: ChannelId,
    },
    /// One-way (sprag) clutch: carries torque from a to b only, overruns when b runs ahead.
    OneWay,
}

impl FrictionLaw {
    /// Signed engagement: positive while the element can carry torque (`P − P_kiss`, or f).
    #[inline]
    pub fn engagement(&self, inputs: &[f64]) -> f64 {
        match self {
            FrictionLaw::Wet {
                kiss_pressure_pa,
                pressure,
                ..
            } => inputs[pressure.0] - kiss_pressure_pa,
            FrictionLaw::Normalised { engagement, .. } => inputs[engagement.0],
            FrictionLaw::OneWay => 1.0,
        }
    }

    /// Magnitude of the sliding torque at slip speed `slip_abs`, N·m (zero for a one-way clutch).
    #[inline]
    pub fn kinetic_torque(&self, slip_abs: f64, inputs: &[f64]) -> f64 {
        match self {
            FrictionLaw::Wet {
                area_radius_faces_m3,
                mu1,
                mu2_s_per_rad,
                mu_max,
                ..
            } => {
                let mu = (mu1 + mu2_s_per_rad * slip_abs).min(*mu_max);
                area_radius_faces_m3 * mu * self.engagement(inputs).max(0.0)
            }
            FrictionLaw::Normalised {
                mu,
                geometry_m,
                normal_force_max_n,
                ..
            } => mu * geometry_m * normal_force_max_n * self.engagement(inputs).max(0.0),
            FrictionLaw::OneWay => 0.0,
        }
    }

    /// Largest torque the locked element holds, N·m (infinite for a one-way clutch in its drive
    /// direction; the sign test is separate).
    #[inline]
    pub fn static_capacity(&self, inputs: &[f64]) -> f64 {
        match self {
            FrictionLaw::Wet {
                area_radius_faces_m3,
                mu_static,
                ..
            } => area_radius_faces_m3 * mu_static * self.engagement(inputs).max(0.0),
            FrictionLaw::Normalised {
                mu,
                peak,
                geometry_m,
                normal_force_max_n,
                ..
            } => peak * mu * geometry_m * normal_force_max_n * self.engagement(inputs).max(0.0),
            FrictionLaw::OneWay => f64::INFINITY,
        }
    }

    /// True for a one-way clutch.
    pub fn is_one_way(&self) -> bool {
        matches!(self, FrictionLaw::OneWay)
    }

    /// The channel that engages it, if any.
    pub fn channel(&self) -> Option<ChannelId> {
        match self {
            FrictionLaw::Wet { pressure, .. } => Some(*pressure),
            FrictionLaw::Normalised { engagement, .. } => Some(*engagement),
            FrictionLaw::OneWay => None,
        }
    }
}

/// A friction element between member `a` and member `b` (or the housing when `b` is `None`: a brake).
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionElement {
    /// Part name.
    pub name: String,
    /// First member.
    pub a: usize,
    /// Second member, or the housing.
    pub b: Option<usize>,
    /// Torque law.
    pub law: FrictionLaw,
}

impl FrictionElement {
    /// Slip speed `ω_a − ω_b`, rad/s.
    #[inline]
    pub fn slip(&self, omega: &[f64]) -> f64 {
        omega[self.a] - self.b.map_or(0.0, |b| omega[b])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wet_clutch_follows_eqs_3_29_and_3_30() {
        let law = FrictionLaw::Wet {
            area_radius_faces_m3: 0.009452,
            mu1: 0.11,
            mu2_s_per_rad: 2e-4,
            mu_max: 0.14,
            mu_static: 0.13,
            kiss_pressure_pa: 145e3,
            pressure: ChannelId(0),
        };
        let inputs = [400e3];
        let expected = 0.009452 * (0.11 + 2e-4 * 50.0) * 255e3;
        assert!((law.kinetic_torque(50.0, &inputs) - expected).abs() < 1e-9);
        // μ is capped at 0.14 beyond 150 rad/s of slip.
        assert!((law.kinetic_torque(500.0, &inputs) - 0.009452 * 0.14 * 255e3).abs() < 1e-9);
        assert_eq!(law.kinetic_torque(50.0, &[100e3]), 0.0);
        assert!((law.static_capacity(&inputs) - 0.009452 * 0.13 * 255e3).abs() < 1e-9);
    }
}
