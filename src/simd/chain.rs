//! The chain walk of [`crate::robot::Robot::visit_chain`] in kappa_phi coordinates, one
//! configuration per lane, and the forward / Jacobian kernels on a group of lanes.

use super::sincos::{sincos, sincos_phi};
use super::{lanes, MAX_LANES, V, V3};
use crate::model::{Convention, JacobianKind};
use pulp::Simd;

/// What a group kernel computes, shared by all groups of a batch.
pub(crate) struct GroupSpec<'a> {
    /// Arc length of each walked segment: ℓ_i, and σ for the last one.
    pub lens: &'a [f64],
    pub conv: Convention,
    pub kind: JacobianKind,
    /// 2m, the length of one configuration.
    pub n_config: usize,
}

/// Per-lane arc quantities (those of `model::Arc` that the chain walk reads).
struct ArcV<S: Simd> {
    c: V<S>,
    s: V<S>,
    kx: V<S>,
    ky: V<S>,
    t: V<S>,
    sinc: V<S>,
    cosc2: V<S>,
}

/// `Arc::from_pair` for kappa_phi, lane-wise (same operations).
#[inline(always)]
fn arc<S: Simd>(kappa: V<S>, phi: V<S>, len: f64) -> ArcV<S> {
    let sp = kappa.0;
    let (s, c) = sincos_phi(phi);
    let t = kappa * len;
    let half = t * 0.5;
    let (sh, ch) = sincos(half);
    let sinc_half = V::select(
        half.abs().lt(V::splat(sp, 1e-8)),
        V::splat(sp, 1.0),
        sh / half,
    );
    ArcV {
        c,
        s,
        kx: kappa * c,
        ky: kappa * s,
        t,
        sinc: sinc_half * ch,
        cosc2: (sinc_half * 0.5) * sinc_half,
    }
}

/// `special::t_minus_sin_over_t3_with_sinc`, lane-wise (series below |t| = 1).
#[inline(always)]
fn t_minus_sin_over_t3<S: Simd>(t: V<S>, sinc: V<S>) -> V<S> {
    const C: [f64; 10] = crate::special::T_MINUS_SIN_SERIES;
    let x = t * t;
    let (x2, x4) = (x * x, (x * x) * (x * x));
    let p01 = x * C[1] + C[0];
    let p23 = x * C[3] + C[2];
    let p45 = x * C[5] + C[4];
    let p67 = x * C[7] + C[6];
    let p89 = x * C[9] + C[8];
    let series = (p01 + x2 * p23) + x4 * ((p45 + x2 * p67) + x4 * p89);
    let direct = (V::splat(t.0, 1.0) - sinc) / x;
    V::select(t.abs().lt(V::splat(t.0, 1.0)), series, direct)
}

/// A pose of lanes: rotation columns and position.
#[derive(Clone, Copy)]
pub(crate) struct PoseV<S: Simd> {
    r: [V3<S>; 3],
    p: V3<S>,
}

/// Lane `k`'s q[j] for every lane of the group (lanes past `count` repeat lane 0).
#[inline(always)]
fn gather<S: Simd>(s: S, q: &[f64], stride: usize, count: usize, j: usize) -> V<S> {
    let mut x = [0.0; MAX_LANES];
    for (k, xk) in x.iter_mut().enumerate().take(lanes::<S>()) {
        let lane = if k < count { k } else { 0 };
        *xk = q[lane * stride + j];
    }
    V::load(s, &x)
}

/// The chain walk over `spec.lens` (eq 16, 39 with E9): `column(c, [v; ω])` gets the spatial
/// twist columns when `TWISTS`, `frame(i + 1, T)` each segment-end frame. Returns the last.
#[inline(always)]
fn walk<S: Simd, const TWISTS: bool>(
    s: S,
    q: &[f64],
    count: usize,
    spec: &GroupSpec,
    mut column: impl FnMut(usize, [V<S>; 6]),
    mut frame: impl FnMut(usize, &PoseV<S>),
) -> PoseV<S> {
    let mut t = PoseV {
        r: [
            V3::splat(s, [1.0, 0.0, 0.0]),
            V3::splat(s, [0.0, 1.0, 0.0]),
            V3::splat(s, [0.0, 0.0, 1.0]),
        ],
        p: V3::splat(s, [0.0; 3]),
    };
    for (i, &len) in spec.lens.iter().enumerate() {
        let kappa = gather(s, q, spec.n_config, count, 2 * i);
        let phi = gather(s, q, spec.n_config, count, 2 * i + 1);
        let a = arc(kappa, phi, len);
        let [r0, r1, z] = t.r;
        if TWISTS {
            let p = t.p;
            let spatial = |rv: V3<S>, rw: V3<S>| {
                let v = rv.add(p.cross(rw));
                [v.0[0], v.0[1], v.0[2], rw.0[0], rw.0[1], rw.0[2]]
            };
            let e1 = r0.scale(a.c).add(r1.scale(a.s));
            let e2 = r1.scale(a.c).sub(r0.scale(a.s));
            let ca = a.cosc2 * (-len * len);
            let cb = (a.t * (len * len)) * t_minus_sin_over_t3(a.t, a.sinc);
            column(
                2 * i,
                spatial(e1.scale(ca).add(z.scale(cb)), e2.scale(V::splat(s, len))),
            );
            let col = match spec.conv {
                Convention::TorsionFree => spatial(
                    e2.scale((a.cosc2 * -len) * a.t),
                    z.scale((a.cosc2 * a.t) * a.t).sub(e1.scale(a.t * a.sinc)),
                ),
                Convention::Paper => spatial(V3::splat(s, [0.0; 3]), z),
            };
            column(2 * i + 1, col);
        }
        // T_i = T_{i−1}·T_loc (eq 16) as in Robot::visit_chain
        let (ax, ay) = (a.kx * len, a.ky * len);
        let u = r0.scale(ax).add(r1.scale(ay));
        let g = u.scale(a.cosc2).add(z.scale(a.sinc));
        t.p = t.p.add(g.scale(V::splat(s, len)));
        let (a0, a1) = (r0.sub(g.scale(ax)), r1.sub(g.scale(ay)));
        let z1 = z.add(u.scale(a.sinc)).sub(z.scale((a.cosc2 * a.t) * a.t));
        let (c0, c1) = match spec.conv {
            Convention::TorsionFree => (a0, a1),
            Convention::Paper => (
                a0.scale(a.c).add(a1.scale(a.s)),
                a1.scale(a.c).sub(a0.scale(a.s)),
            ),
        };
        t.r = [c0, c1, z1];
        frame(i + 1, &t);
    }
    t
}

/// Copies lane k < count of the structure-of-arrays `soa` to `out[k·len ..][..len]`.
#[inline(always)]
fn transpose_out(soa: &[[f64; MAX_LANES]], out: &mut [f64], count: usize) {
    let len = soa.len();
    for (k, o) in out.chunks_exact_mut(len).take(count).enumerate() {
        for (o, x) in o.iter_mut().zip(soa) {
            *o = x[k];
        }
    }
}

/// Scratch for one batch chunk: a structure-of-arrays image of one group's output.
pub(crate) fn scratch_forward(spec: &GroupSpec) -> Vec<[f64; MAX_LANES]> {
    let mut soa = vec![[0.0; MAX_LANES]; 16 * (spec.lens.len() + 1)];
    for f in soa.chunks_exact_mut(16) {
        for i in [0, 5, 10, 15] {
            f[i] = [1.0; MAX_LANES];
        }
    }
    soa
}

/// Scratch for [`jacobian_group`]: 6 × 2m lanes, zero in the columns past the point.
pub(crate) fn scratch_jacobian(spec: &GroupSpec) -> Vec<[f64; MAX_LANES]> {
    vec![[0.0; MAX_LANES]; 6 * spec.n_config]
}

/// Frames Σ0 … Σm of `count` ≤ lanes configurations `q` into `out` (16·(m+1) each).
/// `soa` comes from [`scratch_forward`].
#[inline(always)]
pub(crate) fn forward_group<S: Simd>(
    s: S,
    q: &[f64],
    count: usize,
    spec: &GroupSpec,
    soa: &mut [[f64; MAX_LANES]],
    out: &mut [f64],
) {
    walk::<S, false>(
        s,
        q,
        count,
        spec,
        |_, _| {},
        |f, t| {
            let frame = &mut soa[16 * f..16 * f + 12];
            for i in 0..3 {
                for j in 0..3 {
                    t.r[j].0[i].store(&mut frame[4 * i + j]);
                }
                t.p.0[i].store(&mut frame[4 * i + 3]);
            }
        },
    );
    transpose_out(soa, out, count);
}

/// The 6 × 2m Jacobians of `count` ≤ lanes configurations (row-major, 12m each), of the
/// frame at the end of `spec.lens`. `soa` comes from [`scratch_jacobian`].
#[inline(always)]
pub(crate) fn jacobian_group<S: Simd>(
    s: S,
    q: &[f64],
    count: usize,
    spec: &GroupSpec,
    soa: &mut [[f64; MAX_LANES]],
    out: &mut [f64],
) {
    let n = spec.n_config;
    let t = walk::<S, true>(
        s,
        q,
        count,
        spec,
        |c, x| {
            for (r, v) in x.iter().enumerate() {
                v.store(&mut soa[r * n + c]);
            }
        },
        |_, _| {},
    );
    if spec.kind != JacobianKind::Spatial {
        for c in 0..2 * spec.lens.len() {
            let x: [V<S>; 6] = core::array::from_fn(|r| V::load(s, &soa[r * n + c]));
            for (r, v) in to_kind(spec.kind, x, &t).iter().enumerate() {
                v.store(&mut soa[r * n + c]);
            }
        }
    }
    transpose_out(soa, out, count);
}

/// A spatial twist column [v; ω] as a hybrid [ṗ; ω] or body (Tᵀ-rotated) column, with the
/// operations of `Robot::jacobian_pose_into`.
#[inline(always)]
fn to_kind<S: Simd>(kind: JacobianKind, x: [V<S>; 6], t: &PoseV<S>) -> [V<S>; 6] {
    let p = t.p.0;
    let (wx, wy, wz) = (x[3], x[4], x[5]);
    // ṗ = v + ω × p
    let pd = [
        (x[0] + wy * p[2]) - wz * p[1],
        (x[1] + wz * p[0]) - wx * p[2],
        (x[2] + wx * p[1]) - wy * p[0],
    ];
    if kind == JacobianKind::Body {
        // Rᵀ·ṗ and Rᵀ·ω, summed as nalgebra's gemv does
        let dot = |c: &V3<S>, y: [V<S>; 3]| (c.0[0] * y[0] + c.0[1] * y[1]) + c.0[2] * y[2];
        let w = [wx, wy, wz];
        let [r0, r1, r2] = &t.r;
        [
            dot(r0, pd),
            dot(r1, pd),
            dot(r2, pd),
            dot(r0, w),
            dot(r1, w),
            dot(r2, w),
        ]
    } else {
        [pd[0], pd[1], pd[2], wx, wy, wz]
    }
}
