//! Root location of an event function on an interval (the Illinois variant of regula falsi).

/// Finds where `g` turns negative in `[a, b]`, given `ga = g(a) >= 0` and `gb = g(b) < 0`. Returns
/// the final bracket `(a, b)`, narrower than `t_tol`, with `g(a) >= 0` and `g(b) < 0`; a `g` that
/// jumps (a step input) is bracketed just as well as one that crosses smoothly.
pub fn locate<G: FnMut(f64) -> f64>(
    mut g: G,
    mut a: f64,
    mut ga: f64,
    mut b: f64,
    mut gb: f64,
    t_tol: f64,
) -> (f64, f64) {
    let mut side = 0i8;
    for _ in 0..100 {
        if (b - a).abs() <= t_tol {
            break;
        }
        let mut t = (a * gb - b * ga) / (gb - ga);
        // A secant point hugging an end makes no progress (a flat or jumping g): bisect instead.
        let margin = 0.01 * (b - a);
        if t < a + margin || t > b - margin {
            t = 0.5 * (a + b);
        }
        if !t.is_finite() || t <= a || t >= b {
            t = 0.5 * (a + b);
        }
        let gt = g(t);
        if gt < 0.0 {
            b = t;
            gb = gt;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        } else {
            a = t;
            ga = gt;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
    }
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_cos_root() {
        let (a, b) = locate(f64::cos, 0.0, 1.0, 3.0, 3f64.cos(), 1e-13);
        assert!((a - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(a.cos() >= 0.0 && b.cos() < 0.0 && b - a <= 1e-13);
    }

    #[test]
    fn brackets_a_jump() {
        let g = |t: f64| if t < 0.4 { 0.0 } else { -1.0 };
        let (a, b) = locate(g, 0.3, 0.0, 0.5, -1.0, 1e-12);
        assert!(a < 0.4 && b >= 0.4 && b - a <= 1e-12);
    }
}
