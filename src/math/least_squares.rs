//! The minimum-norm (damped) least-squares solution of a possibly rank-deficient system, by
//! Householder QR alone.
//!
//! nalgebra 0.35's SVD can lose most of its digits on a matrix with an exactly-zero singular
//! value: on the 8 × 3 matrix of `nalgebra_svd_loses_digits_here` below (a k = 1 point's
//! J_1 N, rank 2) its U Σ Vᵀ is off by 6e-4 relative, while the same matrix times 1000 is
//! reproduced to 5e-16 (its issue #1172, a fix still open). So the rank-deficient solve does
//! not use it: a column-pivoted QR reveals the rank, and a second QR solves the reduced,
//! full-rank problem.

use super::SINGULAR_RTOL;
use nalgebra::{DMatrix, DMatrixView, DVector, DVectorView};

/// w = A⁺b damped, argmin ‖Aw − b‖² + d2·‖w‖² of minimum norm, given Aᵀ (`at`, n × r_s):
/// the limit d2 → 0 is the Moore–Penrose solution. Aᵀ P = Q R by column-pivoted QR; the
/// leading diagonal entries of R with |R_ii| > √SINGULAR_RTOL · |R_00| give the rank k (the
/// σ² ≤ SINGULAR_RTOL·σ_max² rule of the Cholesky test); then w = Q_k y with
/// y = argmin ‖M y − Pᵀb‖² + d2‖y‖², M = (R_{0..k,:})ᵀ, solved by the QR of [M; √d2·I].
/// `at` and `b` must be finite.
pub fn min_norm_solve(at: &DMatrixView<f64>, b: &DVectorView<f64>, d2: f64) -> DVector<f64> {
    let (n, rs) = at.shape();
    let qr = at.clone_owned().col_piv_qr();
    let r = qr.r();
    let kmax = n.min(rs);
    let r00 = if kmax > 0 { r[(0, 0)].abs() } else { 0.0 };
    let cut = SINGULAR_RTOL.sqrt() * r00;
    let k = (0..kmax).take_while(|&i| r[(i, i)].abs() > cut).count();
    if k == 0 {
        return DVector::zeros(n);
    }
    // c = Pᵀ b: the right-hand side in the pivoted order of Aᵀ's columns
    let mut c = b.clone_owned();
    qr.p().permute_rows(&mut c);
    // [M; √d2·I] y ≈ [c; 0]
    let mut aug = DMatrix::zeros(rs + k, k);
    aug.view_mut((0, 0), (rs, k))
        .copy_from(&r.view((0, 0), (k, rs)).transpose());
    let sd = d2.sqrt();
    for i in 0..k {
        aug[(rs + i, i)] = sd;
    }
    let mut rhs = DVector::zeros(rs + k);
    rhs.rows_mut(0, rs).copy_from(&c);
    let qr2 = aug.qr();
    qr2.q_tr_mul(&mut rhs);
    let r2 = qr2.r();
    let y = r2
        .solve_upper_triangular(&rhs.rows(0, k))
        .unwrap_or_else(|| DVector::zeros(k)); // R2 is regular: M has full column rank k
    qr.q().columns(0, k) * y
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SVD;

    /// A k = 1 point's Aᵀ = N J_1ᵀ (n = 8, r_s = 3, rank 2), recorded from the planner.
    fn rank2() -> DMatrix<f64> {
        #[rustfmt::skip]
        let v = [
            0.008731556449033706, -0.0014463804713735148, -0.007832811170985781,
            0.0007832921387921745, -0.004940219421261171, 0.0012217104549476128,
            -0.0017891792742621214, 0.0007422844033819508, -0.0015339103076926408,
            0.002448741020550139, 0.0020367134794670658, -0.004771165817895662,
            -6.450612028530839e-5, 0.00158035834486275, -0.0008829447612960974,
            0.002964272378336766, -0.0011478036201537172, -0.00040837202936348273,
            0.0008494818969724304, 0.0011606568657168154, 0.0009036841344891243,
            -0.0006501111232181224, 0.0005617015189941493, -0.0009415287243583321,
        ];
        DMatrix::from_column_slice(8, 3, &v)
    }

    /// Why this module exists: nalgebra's SVD of this matrix does not reproduce it. If a
    /// nalgebra release fixes it, this test fails, and the solve may go back to the SVD.
    #[test]
    fn nalgebra_svd_loses_digits_here() {
        let at = rank2();
        let s = SVD::new(at.clone(), true, true);
        let back = s.u.unwrap() * DMatrix::from_diagonal(&s.singular_values) * s.v_t.unwrap();
        assert!((back - &at).norm() / at.norm() > 1e-6);
        let s1000 = SVD::new(&at * 1000.0, true, true);
        let back =
            s1000.u.unwrap() * DMatrix::from_diagonal(&s1000.singular_values) * s1000.v_t.unwrap();
        assert!((back / 1000.0 - &at).norm() / at.norm() < 1e-14);
    }

    /// w = A⁺b is the w in A's row space whose residual Aw − b is orthogonal to A's range
    /// (Aᵀ(Aw − b) = 0). Both are checked without any SVD; a b in A's range is met exactly.
    #[test]
    fn rank_deficient_solution_is_the_pseudo_inverse() {
        let at = rank2();
        let a = at.transpose();
        // b in A's range: b = A x
        let x = DVector::from_fn(8, |i, _| 0.3 - 0.1 * i as f64);
        let b = &a * &x;
        let w = min_norm_solve(&at.as_view(), &b.as_view(), 0.0);
        let res = &a * &w - &b;
        assert!(res.norm() < 1e-14 * b.norm(), "residual {:e}", res.norm());
        // minimum norm: w has no part in A's null space (its projection onto the row space,
        // by the row space's own QR basis, is w itself)
        let basis = at.clone().qr().q().columns(0, 2).into_owned();
        let proj = &basis * (basis.transpose() * &w);
        assert!((proj - &w).norm() < 1e-13 * w.norm());
        // a b with a part outside the range: the residual is orthogonal to the range
        let b2 = &b + DVector::from_fn(3, |i, _| [1e-3, -2e-3, 5e-4][i]);
        let w2 = min_norm_solve(&at.as_view(), &b2.as_view(), 0.0);
        let r2 = &a * &w2 - &b2;
        assert!((&at * &r2).norm() < 1e-15, "{:e}", (&at * &r2).norm());
    }

    /// Damped and full rank: the closed form Aᵀ(AAᵀ + d2·I)⁻¹b (by LU).
    #[test]
    fn damped_full_rank_matches_the_closed_form() {
        let at = DMatrix::from_fn(7, 4, |i, j| ((i * i * 3 + j * 5 + i * j * 7) as f64).sin());
        assert_eq!(at.rank(1e-10), 4);
        let b = DVector::from_fn(4, |i, _| 1.0 + i as f64);
        for d2 in [0.0, 1e-6, 0.3] {
            let g = at.transpose() * &at + DMatrix::identity(4, 4) * d2;
            let want = &at * g.lu().solve(&b).unwrap();
            let got = min_norm_solve(&at.as_view(), &b.as_view(), d2);
            assert!((&got - &want).norm() < 1e-12 * want.norm(), "d2 = {d2}");
        }
    }

    /// A zero matrix gives w = 0.
    #[test]
    fn zero_matrix_gives_zero() {
        let at = DMatrix::zeros(5, 3);
        let b = DVector::from_element(3, 1.0);
        assert_eq!(
            min_norm_solve(&at.as_view(), &b.as_view(), 0.0),
            DVector::zeros(5)
        );
    }
}
