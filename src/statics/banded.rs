//! The Newton system in absolute disk rotations, where it is block-tridiagonal.
//!
//! With X_k the base-frame rotation increment of disk k, the joint increments are
//! Ω_j = X_j − X_{j−1} (Ω = D·X) and ω_j = R_jᵀΩ_j. In these coordinates every load acts on
//! one disk, so the congruent system Dᵀ·U·J·Uᵀ·D is block-tridiagonal with 3 × 3 blocks: a
//! Newton step, a damped step and the inertia of the stiffness (Sylvester's law) each cost
//! O(N) instead of the O(N³) of a dense factorisation of J.

use super::chain::{skew, Chain, State};
use nalgebra::{Matrix3, Vector3};

/// A block-tridiagonal matrix: `diag[a]`, `upper[a]` = (a, a+1), `lower[a]` = (a+1, a).
#[derive(Debug, Clone)]
pub struct Tridiag {
    pub diag: Vec<Matrix3<f64>>,
    pub upper: Vec<Matrix3<f64>>,
    pub lower: Vec<Matrix3<f64>>,
}

/// Block LU factors of a `Tridiag` (no pivoting across blocks).
pub struct Factor {
    /// Inverses of the pivot blocks, and the multipliers L_a = A(a, a−1)·P_{a−1}⁻¹.
    pivot_inv: Vec<Matrix3<f64>>,
    mult: Vec<Matrix3<f64>>,
    upper: Vec<Matrix3<f64>>,
}

impl Chain {
    /// Dᵀ·U·J·Uᵀ·D for the Jacobian J at `s` (see the module docs).
    pub fn tridiagonal(&self, s: &State) -> Tridiag {
        self.tridiagonal_with_diagonal(s).0
    }

    /// The block-tridiagonal form and the smallest diagonal entry of J (an upper bound of the
    /// smallest eigenvalue of its symmetric part).
    pub fn tridiagonal_with_diagonal(&self, s: &State) -> (Tridiag, f64) {
        let n = self.n();
        let (world_diag, s_load) = self.blocks(s);
        // W_i's diagonal entries are Rayleigh quotients of J (unit vectors U_iᵀe_r at joint i)
        let min_diag = world_diag
            .iter()
            .flat_map(|d| (0..3).map(move |i| d[(i, i)]))
            .fold(f64::INFINITY, f64::min);
        let moment = skew(&self.tip_moment);
        // base-frame joint blocks C(i, j): W_i = R_i·diag_i·R_iᵀ on the diagonal, −S_j above
        // and −S_iᵀ − [M] below; in DᵀCD the terms of joint a + 2 cancel, leaving
        // (a, a) = W_a + S_{a+1} + S_{a+1}ᵀ + [M] + W_{a+1}, (a, a+1) = −S_{a+1} − W_{a+1},
        // (a+1, a) = −S_{a+1}ᵀ − [M] − W_{a+1}
        let mut t = Tridiag {
            diag: Vec::with_capacity(n),
            upper: Vec::with_capacity(n.saturating_sub(1)),
            lower: Vec::with_capacity(n.saturating_sub(1)),
        };
        for a in 0..n {
            if a + 1 < n {
                let (sn, wn) = (&s_load[a + 1], &world_diag[a + 1]);
                t.diag
                    .push(world_diag[a] + sn + sn.transpose() + moment + wn);
                t.upper.push(-sn - wn);
                t.lower.push(-sn.transpose() - moment - wn);
            } else {
                t.diag.push(world_diag[a]);
            }
        }
        (t, min_diag)
    }
}

impl Tridiag {
    /// The symmetric part.
    pub fn symmetric(&self) -> Tridiag {
        let upper: Vec<Matrix3<f64>> = self
            .upper
            .iter()
            .zip(&self.lower)
            .map(|(u, l)| 0.5 * (u + l.transpose()))
            .collect();
        Tridiag {
            diag: self
                .diag
                .iter()
                .map(|d| 0.5 * (d + d.transpose()))
                .collect(),
            lower: upper.iter().map(|u| u.transpose()).collect(),
            upper,
        }
    }

    /// Block (a, a) and (a, a+1) of `self + shift·DᵀD` (DᵀD: 2I, last I; −I beside).
    fn shifted(
        &self,
        a: usize,
        shift: f64,
    ) -> (Matrix3<f64>, Option<Matrix3<f64>>, Option<Matrix3<f64>>) {
        let n = self.diag.len();
        let dd = if a + 1 < n { 2.0 } else { 1.0 };
        let d = self.diag[a] + Matrix3::identity() * (shift * dd);
        let off = Matrix3::identity() * shift;
        let up = (a + 1 < n).then(|| self.upper[a] - off);
        let lo = (a + 1 < n).then(|| self.lower[a] - off);
        (d, up, lo)
    }

    /// Block LU of `self + shift·DᵀD`; None if a pivot block is singular.
    pub fn factor(&self, shift: f64) -> Option<Factor> {
        let n = self.diag.len();
        let mut f = Factor {
            pivot_inv: Vec::with_capacity(n),
            mult: Vec::with_capacity(n),
            upper: Vec::with_capacity(n),
        };
        let mut prev_lower: Option<Matrix3<f64>> = None;
        for a in 0..n {
            let (mut d, up, lo) = self.shifted(a, shift);
            let mult = match prev_lower {
                Some(l) => {
                    let m = l * f.pivot_inv[a - 1];
                    d -= m * f.upper[a - 1];
                    m
                }
                None => Matrix3::zeros(),
            };
            let inv = d.try_inverse()?;
            if !inv.iter().all(|x| x.is_finite()) {
                return None;
            }
            f.pivot_inv.push(inv);
            f.mult.push(mult);
            f.upper.push(up.unwrap_or_else(Matrix3::zeros));
            prev_lower = lo;
        }
        Some(f)
    }

    /// Number of negative eigenvalues of the symmetric `self − sigma·DᵀD` (its inertia, by
    /// block LDLᵀ and Haynsworth's additivity); None at a singular pivot.
    pub fn negative_count(&self, sigma: f64) -> Option<usize> {
        let n = self.diag.len();
        let mut count = 0;
        let mut carry = Matrix3::zeros(); // A(a, a−1)·P⁻¹·A(a−1, a)
        for a in 0..n {
            let dd = if a + 1 < n { 2.0 } else { 1.0 };
            let p = self.diag[a] - carry - Matrix3::identity() * (sigma * dd);
            // scalar LDLᵀ of the 3 × 3 pivot: the signs of its pivots are its inertia (one
            // division per pivot: the chain of blocks is serial, so its latency is the cost)
            let d1 = p[(0, 0)];
            let i1 = 1.0 / d1;
            let l10 = p[(1, 0)] * i1;
            let l20 = p[(2, 0)] * i1;
            let d2 = p[(1, 1)] - l10 * p[(1, 0)];
            let i2 = 1.0 / d2;
            let l21 = (p[(2, 1)] - l20 * p[(1, 0)]) * i2;
            let d3 = p[(2, 2)] - l20 * p[(2, 0)] - l21 * l21 * d2;
            let i3 = 1.0 / d3;
            for x in [d1, d2, d3] {
                if x == 0.0 || !x.is_finite() {
                    return None;
                }
                count += usize::from(x < 0.0);
            }
            if a + 1 < n {
                // Uᵀ·P⁻¹·U = Yᵀ·diag(d)⁻¹·Y with Y = L⁻¹·U, U = A(a, a+1) = upper + σI
                let u = self.upper[a] + Matrix3::identity() * sigma;
                let y0 = u.row(0);
                let y1 = u.row(1) - y0 * l10;
                let y2 = u.row(2) - y0 * l20 - y1 * l21;
                carry = y0.transpose() * (y0 * i1)
                    + y1.transpose() * (y1 * i2)
                    + y2.transpose() * (y2 * i3);
            }
        }
        Some(count)
    }
}

impl Factor {
    /// Solves for `k` right-hand sides at once, in place: block a's k vectors are
    /// `x[a·k .. (a+1)·k]` (the columns are independent, so their serial chains overlap).
    pub fn solve_columns_in_place(&self, x: &mut [Vector3<f64>], k: usize) {
        let n = x.len() / k;
        for a in 1..n {
            let (done, rest) = x.split_at_mut(a * k);
            for (xa, prev) in rest[..k].iter_mut().zip(&done[(a - 1) * k..]) {
                *xa -= self.mult[a] * prev;
            }
        }
        for a in (0..n).rev() {
            let (head, tail) = x.split_at_mut((a + 1) * k);
            let xa = &mut head[a * k..];
            if a + 1 < n {
                for (v, next) in xa.iter_mut().zip(&tail[..k]) {
                    *v -= self.upper[a] * next;
                }
            }
            for v in xa.iter_mut() {
                *v = self.pivot_inv[a] * *v;
            }
        }
    }

    /// Solves in place: `x` holds the right-hand side on entry and the solution on return.
    pub fn solve_in_place(&self, x: &mut [Vector3<f64>]) {
        let n = x.len();
        for a in 1..n {
            x[a] -= self.mult[a] * x[a - 1];
        }
        for a in (0..n).rev() {
            if a + 1 < n {
                let next = x[a + 1];
                x[a] -= self.upper[a] * next;
            }
            x[a] = self.pivot_inv[a] * x[a];
        }
    }
}

/// The joint-frame step ω for the local right-hand side `b` (3 per joint): solves
/// (J + shift·I)·ω = b through the block-tridiagonal form. Returns the solution in `b`.
pub fn solve_local(s: &State, f: &Factor, b: &mut [Vector3<f64>]) {
    let n = b.len();
    // Dᵀ·(U·b)
    for (bj, u) in b.iter_mut().zip(&s.world[1..]) {
        *bj = u * *bj;
    }
    for a in 0..n.saturating_sub(1) {
        let next = b[a + 1];
        b[a] -= next;
    }
    f.solve_in_place(b);
    // ω_j = U_jᵀ(x_j − x_{j−1})
    for j in (0..n).rev() {
        let om = if j > 0 { b[j] - b[j - 1] } else { b[0] };
        b[j] = s.world[j + 1].transpose() * om;
    }
}
