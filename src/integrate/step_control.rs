//! What the one-step methods share around a step: the scaled error norm and the step-size
//! controller (Hairer, Nørsett & Wanner, Solving ODEs I, sec. II.4).

/// Root-mean-square of the scaled errors whose squares sum to `sum_of_squares` over `count`
/// components; a non-finite norm is infinite (no step size helps: the caller checks the slope).
#[inline]
pub fn rms_error(sum_of_squares: f64, count: usize) -> f64 {
    let error = if count > 0 {
        (sum_of_squares / count as f64).sqrt()
    } else {
        0.0
    };
    if error.is_finite() {
        error
    } else {
        f64::INFINITY
    }
}

/// Factor for the next step size after a step with scaled error `error`, of a method whose error
/// estimate has order `q` (`exponent` = −1/(q+1)): the elementary controller with safety factor
/// 0.9, limited to [0.2, 5], and no growth after a rejection or while `hold` is set.
#[inline]
pub fn step_factor(error: f64, exponent: f64, hold: bool) -> f64 {
    let factor = if error == 0.0 {
        5.0
    } else {
        (0.9 * error.powf(exponent)).clamp(0.2, 5.0)
    };
    if error > 1.0 || hold {
        factor.min(1.0)
    } else {
        factor
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn norm_and_factor() {
        assert_eq!(rms_error(8.0, 2), 2.0);
        assert_eq!(rms_error(f64::NAN, 2), f64::INFINITY);
        assert_eq!(rms_error(0.0, 0), 0.0);
        // Error 1/32 with exponent -1/5 asks for twice the step, less the safety factor.
        assert!((step_factor(1.0 / 32.0, -0.2, false) - 1.8).abs() < 1e-12);
        assert_eq!(step_factor(0.0, -0.2, false), 5.0);
        assert_eq!(step_factor(0.0, -0.2, true), 1.0);
        assert!(step_factor(4.0, -0.2, false) < 1.0);
        assert_eq!(step_factor(1e9, -0.2, false), 0.2);
    }
}
