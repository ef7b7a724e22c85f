//! Dense linear algebra for assembling a mode of the network (done once per mode, not per step).

use nalgebra::{DMatrix, SVD};

/// Relative singular-value threshold below which a direction counts as null.
const RANK_TOLERANCE: f64 = 1e-10;
/// The same threshold for the squared singular values of GᵀG.
const GRAM_RANK_TOLERANCE: f64 = 1e-13;

/// Numerical rank and an orthonormal basis of the null space of `g` (r × n), as an n × k matrix.
pub fn null_space(g: &DMatrix<f64>) -> (usize, DMatrix<f64>) {
    let n = g.ncols();
    if g.nrows() == 0 {
        return (0, DMatrix::identity(n, n));
    }
    // SVD of the square Gram matrix GᵀG gives the right singular vectors of G for every n,
    // including the case r < n where a thin SVD of G would drop the null directions.
    let gram = g.transpose() * g;
    let svd = SVD::new(gram, false, true);
    let v_t = svd.v_t.expect("SVD computed with V");
    let s = &svd.singular_values;
    let s_max = s.iter().cloned().fold(0.0, f64::max);
    // The Gram matrix squares the singular values: its noise floor is ~1e-16 of the largest.
    let threshold = GRAM_RANK_TOLERANCE * s_max.max(1e-300);
    let null_rows: Vec<usize> = (0..n).filter(|&i| s[i] <= threshold).collect();
    let rank = n - null_rows.len();
    let mut basis = DMatrix::zeros(n, null_rows.len());
    for (col, &row) in null_rows.iter().enumerate() {
        for j in 0..n {
            basis[(j, col)] = v_t[(row, j)];
        }
    }
    (rank, basis)
}

/// Moore–Penrose pseudo-inverse; it gives the minimum-norm constraint torques when locked elements
/// make the constraints redundant.
pub fn pseudo_inverse(a: &DMatrix<f64>) -> DMatrix<f64> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return DMatrix::zeros(a.ncols(), a.nrows());
    }
    let svd = SVD::new(a.clone(), true, true);
    let s_max = svd.singular_values.iter().cloned().fold(0.0, f64::max);
    svd.pseudo_inverse(RANK_TOLERANCE * s_max.max(1e-300))
        .expect("SVD computed with U and V")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_space_of_a_gear_pair() {
        // ω_a − 2 ω_b = 0 leaves one direction, proportional to (2, 1).
        let g = DMatrix::from_row_slice(1, 2, &[1.0, -2.0]);
        let (rank, n) = null_space(&g);
        assert_eq!(rank, 1);
        assert_eq!(n.ncols(), 1);
        assert!((n[(0, 0)] / n[(1, 0)] - 2.0).abs() < 1e-12);
        assert!((g * &n).norm() < 1e-12);
    }

    #[test]
    fn redundant_rows_lower_the_rank() {
        let g = DMatrix::from_row_slice(2, 3, &[1.0, -1.0, 0.0, 2.0, -2.0, 0.0]);
        let (rank, n) = null_space(&g);
        assert_eq!(rank, 1);
        assert_eq!(n.ncols(), 2);
    }
}
