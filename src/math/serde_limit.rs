//! Serde forms of a limit that may be unbounded: an infinite lower or upper limit is written as
//! "none" (`None` in RON, `null` in JSON), a finite one as its number. JSON has no infinities, and a
//! scene must survive the round trip through JSON that parameter sweeps make.

use serde::{Deserialize, Deserializer, Serializer};

/// Writes an infinite limit as none, a finite one as its number.
fn write<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_some(v)
    } else {
        s.serialize_none()
    }
}

/// Reads none as `unbounded`.
fn read<'de, D: Deserializer<'de>>(d: D, unbounded: f64) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(unbounded))
}

/// A lower limit: none means −∞.
pub mod lower {
    use serde::{Deserializer, Serializer};

    /// Writes −∞ as none.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        super::write(v, s)
    }

    /// Reads none as −∞.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        super::read(d, none())
    }

    /// The default: unbounded.
    pub fn none() -> f64 {
        f64::NEG_INFINITY
    }
}

/// An upper limit: none means +∞.
pub mod upper {
    use serde::{Deserializer, Serializer};

    /// Writes +∞ as none.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        super::write(v, s)
    }

    /// Reads none as +∞.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        super::read(d, none())
    }

    /// The default: unbounded.
    pub fn none() -> f64 {
        f64::INFINITY
    }
}
