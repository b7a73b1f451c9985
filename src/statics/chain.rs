//! The disk chain of `tdcr.mjcf.to_mjcf` as a mechanical system: its frames, the equilibrium
//! residual (generalised forces at the ball joints) and that residual's Jacobian.
//!
//! Coordinates. Joint j holds the rotation R_j of disk j relative to disk j−1; a step of the
//! solver composes R_j ← R_j·exp([ω_j]) with ω_j in disk j's own frame, which is MuJoCo's
//! ball-joint velocity basis. Disk j sits at T_{j−1}·Trans(ds/2)·R_j·Trans(ds/2), its joint
//! anchor halfway between the disks.
//!
//! Residual g_j = ∂E/∂ω_j (N·m, disk j's frame), zero at equilibrium, with the energy
//! E = Σ ½k_j|θ_j|² + Σ T·L − Σ F_k·p_k (θ_j = log R_j: MuJoCo's ball spring −k·θ is exactly
//! this energy's force) and the space-fixed tip moment M, which adds −R_jᵀM to every joint.

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};

/// The chain with its loads; built once per solve.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Disk pitch of disk j's segment (m), j = 0 … N−1 for the moving disks 1 … N.
    pub ds: Vec<f64>,
    /// Segment (0-based) of each moving disk.
    pub segment: Vec<usize>,
    /// Ball-joint stiffness EI/ds (N·m/rad).
    pub stiffness: Vec<f64>,
    /// Weight of each moving disk, m·g (N, base frame).
    pub weight: Vec<Vector3<f64>>,
    /// Each tendon's hole in its disks' frames, (R cos β, R sin β, 0) (m).
    pub hole: Vec<Vector3<f64>>,
    /// Number of joints each tendon spans from the base (its termination disk index).
    pub span: Vec<usize>,
    /// Tendon pulls (N).
    pub tension: Vec<f64>,
    /// Tip force and moment at the end disk's origin (N, N·m; base frame).
    pub tip_force: Vector3<f64>,
    pub tip_moment: Vector3<f64>,
    /// Per joint the distinct holes of the pulling tendons through it, each with the summed
    /// pull of its tendons (tendons through one hole have one chord); from `group_pulls`.
    pub pulls: Vec<Vec<(Vector3<f64>, f64)>>,
}

/// Frames and residual of one configuration.
#[derive(Debug, Clone)]
pub struct State {
    pub rot: Vec<UnitQuaternion<f64>>,
    /// Each joint's rotation as a matrix and its rotation vector θ_j = log R_j.
    pub rmat: Vec<Matrix3<f64>>,
    pub theta: Vec<Vector3<f64>>,
    /// World rotation and origin of disks 0 … N (0: the base disk).
    pub world: Vec<Matrix3<f64>>,
    pub origin: Vec<Vector3<f64>>,
    /// Joint anchors of joints 1 … N (index j − 1).
    pub anchor: Vec<Vector3<f64>>,
    /// Residual, 3 per joint, in each disk's frame; the part without the tip moment.
    pub g: DVector<f64>,
    pub g_conservative: DVector<f64>,
    /// Largest single contribution to any residual component (N·m): the tolerance scale.
    pub scale: f64,
}

#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation vector (axis·angle, |θ| ≤ π) of a unit quaternion, as MuJoCo's `mju_subQuat`.
#[inline]
pub fn log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = if q.w < 0.0 {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        *q
    };
    q.scaled_axis()
}

impl Chain {
    pub fn n(&self) -> usize {
        self.ds.len()
    }

    /// Fills `pulls` from `hole`, `span` and `tension`: for joint j (0-based) the tendons with
    /// a chord from disk j to disk j + 1 and a non-zero pull, merged by hole.
    pub fn group_pulls(&mut self) {
        self.pulls = (0..self.n())
            .map(|j| {
                let mut out: Vec<(Vector3<f64>, f64)> = Vec::new();
                for t in
                    (0..self.span.len()).filter(|&t| self.span[t] > j && self.tension[t] != 0.0)
                {
                    match out.iter_mut().find(|(h, _)| *h == self.hole[t]) {
                        Some((_, pull)) => *pull += self.tension[t],
                        None => out.push((self.hole[t], self.tension[t])),
                    }
                }
                out
            })
            .collect();
    }

    /// Chord of tendon hole `h` across joint j (parent frame), and its lever v = ds/2·e_z + h.
    #[inline]
    fn chord(&self, r: &Matrix3<f64>, j: usize, h: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let half = Vector3::new(0.0, 0.0, 0.5 * self.ds[j]);
        let v = half + h;
        (half + r * v - h, v)
    }

    /// Forward kinematics and the residual at the joint rotations `rot`.
    pub fn evaluate(&self, rot: Vec<UnitQuaternion<f64>>) -> State {
        let mut s = State {
            rot,
            rmat: Vec::new(),
            theta: Vec::new(),
            world: Vec::new(),
            origin: Vec::new(),
            anchor: Vec::new(),
            g: DVector::zeros(0),
            g_conservative: DVector::zeros(0),
            scale: 0.0,
        };
        self.evaluate_in_place(&mut s);
        s
    }

    /// `s` evaluated at the joint rotations `s.rot` (its buffers reused: the line search
    /// evaluates many trial points).
    pub fn evaluate_in_place(&self, s: &mut State) {
        let n = self.n();
        let State {
            rot,
            rmat,
            theta,
            world,
            origin,
            anchor,
            g,
            g_conservative,
            scale: _,
        } = s;
        world.clear();
        origin.clear();
        anchor.clear();
        world.push(Matrix3::identity());
        origin.push(Vector3::zeros());
        rmat.clear();
        rmat.extend(rot.iter().map(|q| q.to_rotation_matrix().into_inner()));
        theta.clear();
        theta.extend(rot.iter().map(log));
        for j in 0..n {
            let half = 0.5 * self.ds[j];
            let a = origin[j] + world[j].column(2) * half;
            let w = world[j] * rmat[j];
            origin.push(a + w.column(2) * half);
            world.push(w);
            anchor.push(a);
        }
        if g.len() != 3 * n {
            *g = DVector::zeros(3 * n);
        }
        let mut scale = 0.0f64;
        // suffix sums of the loads distal to joint j: ΣF and Σ p×F
        let mut fsum = self.tip_force;
        let mut msum = origin[n].cross(&self.tip_force);
        for j in (0..n).rev() {
            fsum += self.weight[j];
            msum += origin[j + 1].cross(&self.weight[j]);
            let spring = theta[j] * self.stiffness[j];
            let mut tendon = Vector3::zeros();
            for (hole, pull) in &self.pulls[j] {
                let (c, v) = self.chord(&rmat[j], j, hole);
                // one division: v × (Rᵀc)·T/|c|
                tendon += v.cross(&rmat[j].tr_mul(&c)) * (*pull / c.norm());
            }
            // −Σ (p_k − a_j) × F_k in the base frame, then in disk j's frame
            let load = world[j + 1].transpose() * (anchor[j].cross(&fsum) - msum);
            scale = scale.max(spring.amax()).max(tendon.amax()).max(load.amax());
            g.fixed_rows_mut::<3>(3 * j)
                .copy_from(&(spring + tendon + load));
        }
        g_conservative.clone_from(g);
        if self.tip_moment != Vector3::zeros() {
            for j in 0..n {
                let m = world[j + 1].transpose() * self.tip_moment;
                scale = scale.max(m.amax());
                let mut gj = g.fixed_rows_mut::<3>(3 * j);
                gj -= m;
            }
        }
        s.scale = scale;
    }

    /// Potential energy of the conservative loads (J): springs, tendons (T·L), weights and
    /// the tip force. The tip moment has none (a space-fixed moment is not conservative).
    pub fn energy(&self, s: &State) -> f64 {
        let n = self.n();
        let mut e = 0.0;
        for j in 0..n {
            e += 0.5 * self.stiffness[j] * log(&s.rot[j]).norm_squared();
            e -= self.weight[j].dot(&s.origin[j + 1]);
        }
        e -= self.tip_force.dot(&s.origin[n]);
        e + self
            .tendon_lengths(s)
            .iter()
            .zip(&self.tension)
            .map(|(l, t)| l * t)
            .sum::<f64>()
    }

    /// Base-referenced length of every tendon: the sum of its chords (m).
    pub fn tendon_lengths(&self, s: &State) -> Vec<f64> {
        (0..self.span.len())
            .map(|t| {
                (0..self.span[t])
                    .map(|j| self.chord(&s.rmat[j], j, &self.hole[t]).0.norm())
                    .sum()
            })
            .collect()
    }

    /// ∂L_t/∂ω_j for every tendon (columns) and joint (rows, 3 each): ∂g/∂T.
    pub fn tendon_gradients(&self, s: &State) -> DMatrix<f64> {
        let n = self.n();
        let mut out = DMatrix::zeros(3 * n, self.span.len());
        for j in 0..n {
            let r = s.rmat[j];
            for t in 0..self.span.len() {
                if self.span[t] > j {
                    let (c, v) = self.chord(&r, j, &self.hole[t]);
                    let d = v.cross(&r.tr_mul(&c)) / c.norm();
                    out.fixed_view_mut::<3, 1>(3 * j, t).copy_from(&d);
                }
            }
        }
        out
    }

    /// The joint's own 3 × 3 block from its spring and tendon chords, the second derivative of
    /// ½k|θ|² + Σ T·L along R_j·exp([ω]), turned into the base frame (W = U·H·Uᵀ with U disk
    /// j's world rotation): every vector of the formula is turned instead of the matrix.
    fn local_block_world(&self, s: &State, j: usize) -> Matrix3<f64> {
        let a = s.theta[j].norm();
        // β = 1/θ² − (1 + cos θ)/(2θ sin θ), the [θ]² coefficient of J_r⁻¹(θ); with
        // (1 + cos θ)/sin θ = cot(θ/2) = |w|/|v| of the joint's quaternion: no trigonometry
        let beta = if a < 1e-4 {
            1.0 / 12.0 + a * a / 720.0
        } else {
            let q = s.rot[j].quaternion();
            1.0 / (a * a) - q.w.abs() / (2.0 * a * q.imag().norm())
        };
        let (parent, child) = (&s.world[j], &s.world[j + 1]);
        // [θ]² = θθᵀ − |θ|²I
        let th = child * s.theta[j];
        let mut h = (Matrix3::identity() * (1.0 - beta * a * a) + th * th.transpose() * beta)
            * self.stiffness[j];
        for (hole, pull) in &self.pulls[j] {
            let (c, v) = self.chord(&s.rmat[j], j, hole);
            let inv_len = 1.0 / c.norm();
            // the chord direction and the lever, base frame
            let w = parent * (c * inv_len);
            let v = child * v;
            // ∂c/∂ω = −R[v], so (∂c/∂ω)ᵀ(I − uuᵀ)(∂c/∂ω) = [v]ᵀ(I − wwᵀ)[v]
            // = |v|²I − vvᵀ − (w × v)(w × v)ᵀ
            let wxv = w.cross(&v);
            let wv = w * v.transpose();
            h += (Matrix3::identity() * v.norm_squared()
                - v * v.transpose()
                - wxv * wxv.transpose())
                * (inv_len * *pull)
                + (0.5 * (wv + wv.transpose()) - Matrix3::identity() * w.dot(&v)) * *pull;
        }
        h
    }

    /// Jacobian ∂g_i/∂ω_j (3N × 3N) of the residual field at `s`.
    ///
    /// The weights and the tip force couple every pair of joints: for i < j the block is
    /// −R_iᵀ S_j R_j with S_j = Σ_{k ≥ j} ((p_k − a_j) F_kᵀ − ((p_k − a_j)·F_k) I) (base frame),
    /// symmetric across the diagonal. The diagonal adds the joint's own block, −R_jᵀ sym(S_j) R_j
    /// and ½[g_j] (the difference between the chart Hessian and the derivative of the residual
    /// field, zero at equilibrium). The tip moment adds −R_jᵀ[M]R_i for i ≤ j (not symmetric).
    pub fn jacobian(&self, s: &State) -> DMatrix<f64> {
        let n = self.n();
        let mut jac = DMatrix::zeros(3 * n, 3 * n);
        let (diag, s_load) = self.blocks(s);
        let moment = skew(&self.tip_moment);
        let has_moment = self.tip_moment != Vector3::zeros();
        for (j, d) in diag.iter().enumerate() {
            let u = &s.world[j + 1];
            jac.fixed_view_mut::<3, 3>(3 * j, 3 * j)
                .copy_from(&(u.transpose() * d * u));
        }
        for i in 0..n {
            let rit = s.world[i + 1].transpose();
            for (j, sj) in s_load.iter().enumerate().skip(i + 1) {
                let b = -(rit * sj * s.world[j + 1]);
                jac.fixed_view_mut::<3, 3>(3 * i, 3 * j).copy_from(&b);
                let mut bt = b.transpose();
                if has_moment {
                    bt -= s.world[j + 1].transpose() * moment * s.world[i + 1];
                }
                jac.fixed_view_mut::<3, 3>(3 * j, 3 * i).copy_from(&bt);
            }
        }
        jac
    }

    /// Each joint's diagonal Jacobian block turned into the base frame, U_j·J_jj·U_jᵀ, and the
    /// load matrices S_j (base frame) that couple it to the joints before it.
    pub fn blocks(&self, s: &State) -> (Vec<Matrix3<f64>>, Vec<Matrix3<f64>>) {
        let n = self.n();
        // suffix sums: ΣF, Σ p Fᵀ, Σ p·F
        let mut fsum = self.tip_force;
        let mut psum = s.origin[n] * self.tip_force.transpose();
        let mut dsum = s.origin[n].dot(&self.tip_force);
        let mut diag = vec![Matrix3::zeros(); n];
        let mut s_load = vec![Matrix3::zeros(); n];
        let moment = skew(&self.tip_moment);
        for j in (0..n).rev() {
            let f = &self.weight[j];
            fsum += f;
            psum += s.origin[j + 1] * f.transpose();
            dsum += s.origin[j + 1].dot(f);
            let a = &s.anchor[j];
            let sj = psum - a * fsum.transpose() - Matrix3::identity() * (dsum - a.dot(&fsum));
            let g = s.world[j + 1] * s.g_conservative.fixed_rows::<3>(3 * j);
            diag[j] = self.local_block_world(s, j) - (0.5 * (sj + sj.transpose()) + moment)
                + skew(&g) * 0.5;
            s_load[j] = sj;
        }
        (diag, s_load)
    }

    /// The joint rotations after the step `dw` (3 per joint, each in its disk's frame); the
    /// solver uses [`Chain::step_into`], the tests this.
    #[cfg(test)]
    pub fn step(
        rot: &[UnitQuaternion<f64>],
        dw: &DVector<f64>,
        alpha: f64,
    ) -> Vec<UnitQuaternion<f64>> {
        let mut out = Vec::with_capacity(rot.len());
        Self::step_into(rot, dw, alpha, &mut out);
        out
    }

    /// [`Chain::step`] into `out` (its buffer reused).
    pub fn step_into(
        rot: &[UnitQuaternion<f64>],
        dw: &DVector<f64>,
        alpha: f64,
        out: &mut Vec<UnitQuaternion<f64>>,
    ) {
        out.clear();
        out.extend(rot.iter().enumerate().map(|(j, q)| {
            let w = dw.fixed_rows::<3>(3 * j).into_owned() * alpha;
            let mut next = q * UnitQuaternion::from_scaled_axis(w);
            next.renormalize();
            next
        }));
    }
}
