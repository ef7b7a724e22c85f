//! The part kind `BandBrake(...)`: its fields as a scene writes them, their checks, and the
//! friction element it builds ([`BandBrakeLaw`], a brake from the drum to the case).

#![allow(non_snake_case)] // field names carry their units (`_Pa`)

use crate::law::BandBrakeLaw;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use shiftlab::plant::Direction;
use shiftlab::scene::SceneError;
use shiftlab::scene::part::{Part, PartCtx};
use std::f64::consts::TAU;

/// The slip direction (`drum` speed, the case being still) in which the drum drags the band from
/// its apply end towards its anchor: the band's self-energising direction. The same direction of
/// the torque the locked band carries (the torque that would turn the drum that way) is the
/// energising one for its capacity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum Energising {
    /// The drum turning (or pushed) forward, positive speed, energises the band.
    Forward,
    /// The drum turning (or pushed) backward energises the band.
    Backward,
}

impl From<Energising> for Direction {
    fn from(e: Energising) -> Direction {
        match e {
            Energising::Forward => Direction::Forward,
            Energising::Backward => Direction::Backward,
        }
    }
}

/// A band brake: a band around the drum of member `drum`, anchored to the case, applied by a
/// servo of area `servo_area_m2` from the pressure channel `pressure`. Capacity and sliding torque
/// follow the capstan relation, `T_apply · (e^(μθ) − 1)` in the `energising` direction and
/// `T_apply · (1 − e^(−μθ))` in the other, `T_apply = A_servo · r · max(P − P_return, 0)` (see
/// [`crate::law`] for the law and its sources).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "BandBrake", deny_unknown_fields)]
pub struct BandBrakeSpec {
    /// Part name.
    pub name: String,
    /// The member the drum belongs to.
    pub drum: String,
    /// Servo apply-pressure channel, Pa.
    pub pressure: String,
    /// Servo piston area, m².
    pub servo_area_m2: f64,
    /// Drum radius at the lining, m.
    pub drum_radius_m: f64,
    /// Wrap angle, rad (give this or `wrap_angle_deg`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrap_angle_rad: Option<f64>,
    /// Wrap angle, degrees (give this or `wrap_angle_rad`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrap_angle_deg: Option<f64>,
    /// Turns of band around the drum over which the tension builds: 1 for a single-wrap band, 2
    /// for a double-wrap band whose halves pull in series. The wrap angle is at most 2π per wrap.
    #[serde(default = "one_wrap")]
    pub wraps: u32,
    /// Friction coefficient of the locked band.
    pub mu_static: f64,
    /// Sliding friction coefficient at zero slip.
    pub mu_kinetic: f64,
    /// Slope of the sliding μ over slip speed, s/rad (≥ 0; the wet clutch's μ2).
    #[serde(default)]
    pub mu_kinetic_slope_s_per_rad: f64,
    /// Cap on the sliding μ; needed when the slope is not zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_kinetic_max: Option<f64>,
    /// Pressure that balances the servo's return spring, Pa.
    #[serde(default)]
    pub return_pressure_Pa: f64,
    /// The slip direction that energises the band.
    pub energising: Energising,
}

fn one_wrap() -> u32 {
    1
}

/// Most wraps a band may have (single- and double-wrap bands are built).
const MAX_WRAPS: u32 = 2;

impl BandBrakeSpec {
    /// The wrap angle in rad, checked to lie in (0, 2π · wraps].
    fn wrap_angle(&self, ctx: &PartCtx<'_>) -> Result<f64, SceneError> {
        if !(1..=MAX_WRAPS).contains(&self.wraps) {
            return Err(ctx.err(
                "wraps",
                format!(
                    "expected 1 (a single-wrap band) or 2 (a double-wrap band), got {}",
                    self.wraps
                ),
            ));
        }
        let (field, theta, shown) = match (self.wrap_angle_rad, self.wrap_angle_deg) {
            (Some(rad), None) => ("wrap_angle_rad", rad, format!("{rad} rad")),
            (None, Some(deg)) => ("wrap_angle_deg", deg.to_radians(), format!("{deg}°")),
            (Some(_), Some(_)) => {
                return Err(ctx.err(
                    "wrap_angle_deg",
                    "the wrap angle is given twice: keep `wrap_angle_rad` or `wrap_angle_deg`",
                ));
            }
            (None, None) => {
                return Err(ctx.err_in(
                    &[],
                    "",
                    "missing the wrap angle: give `wrap_angle_rad` or `wrap_angle_deg`",
                ));
            }
        };
        let max = TAU * f64::from(self.wraps);
        if theta > 0.0 && theta <= max {
            Ok(theta)
        } else {
            let band = if self.wraps == 1 {
                "a single-wrap band wraps at most 360°"
            } else {
                "a double-wrap band wraps at most 720°"
            };
            Err(ctx.err(
                field,
                format!(
                    "expected a wrap angle in (0, {max_deg}°], got {shown} ({band}; set `wraps` \
                     for a double-wrap band)",
                    max_deg = 360 * self.wraps
                ),
            ))
        }
    }
}

/// Checks that `mu` (field `field`) is a friction coefficient in (0, 1].
fn friction_coefficient(ctx: &PartCtx<'_>, field: &str, mu: f64) -> Result<(), SceneError> {
    if mu > 0.0 && mu <= 1.0 {
        Ok(())
    } else {
        Err(ctx.err(
            field,
            format!("expected a friction coefficient in (0, 1], got {mu}"),
        ))
    }
}

impl Part for BandBrakeSpec {
    const KIND: &'static str = "BandBrake";

    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, ctx: &mut PartCtx<'_>) -> Result<(), SceneError> {
        let drum = ctx.member("drum", &self.drum)?;
        let pressure = ctx.channel("pressure", &self.pressure)?;
        ctx.positive(
            "servo_area_m2",
            self.servo_area_m2,
            "servo piston area in m²",
        )?;
        ctx.positive("drum_radius_m", self.drum_radius_m, "drum radius in m")?;
        let wrap_angle_rad = self.wrap_angle(ctx)?;
        friction_coefficient(ctx, "mu_static", self.mu_static)?;
        friction_coefficient(ctx, "mu_kinetic", self.mu_kinetic)?;
        let slope = self.mu_kinetic_slope_s_per_rad;
        if !(slope >= 0.0 && slope.is_finite()) {
            return Err(ctx.err(
                "mu_kinetic_slope_s_per_rad",
                format!("expected a slope >= 0 s/rad, got {slope}"),
            ));
        }
        let mu_kinetic_max = match self.mu_kinetic_max {
            Some(max) => {
                friction_coefficient(ctx, "mu_kinetic_max", max)?;
                if max < self.mu_kinetic {
                    return Err(ctx.err(
                        "mu_kinetic_max",
                        format!(
                            "mu_kinetic_max = {max} is below mu_kinetic = {}",
                            self.mu_kinetic
                        ),
                    ));
                }
                max
            }
            None if slope > 0.0 => {
                return Err(ctx.err(
                    "mu_kinetic_slope_s_per_rad",
                    "a sliding μ that rises with slip needs a cap: add `mu_kinetic_max`",
                ));
            }
            None => f64::INFINITY,
        };
        let p_return = self.return_pressure_Pa;
        if !(p_return >= 0.0 && p_return.is_finite()) {
            return Err(ctx.err(
                "return_pressure_Pa",
                format!("expected a pressure >= 0 Pa, got {p_return}"),
            ));
        }
        ctx.add_friction(
            drum,
            None,
            BandBrakeLaw {
                servo_area_m2: self.servo_area_m2,
                drum_radius_m: self.drum_radius_m,
                wrap_angle_rad,
                mu_static: self.mu_static,
                mu_kinetic: self.mu_kinetic,
                mu_kinetic_slope_s_per_rad: slope,
                mu_kinetic_max,
                return_pressure_pa: p_return,
                energising: self.energising.into(),
                pressure,
            },
        );
        Ok(())
    }
}
