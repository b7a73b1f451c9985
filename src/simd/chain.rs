//! The chain walk of [`crate::robot::Robot::visit_chain`] in kappa_phi coordinates, one
//! configuration per lane, and the forward / Jacobian kernels on a group of lanes.

use super::sincos::{sincos, sincos_phi, MEDIUM_LIMIT};
use super::{all, has_transpose4, lanes, transpose4, MAX_LANES, V, V3};
use crate::model::{Convention, JacobianKind};
use crate::robot::MAX_ANGLE;
use pulp::Simd;

/// What a group kernel computes, shared by all groups of a batch.
pub(crate) struct GroupSpec<'a> {
    /// Arc length of each walked segment: ℓ_i, and σ for the last one.
    pub lens: &'a [f64],
    /// max(ℓ_i, 1) of every segment, for the angle check of `Robot::check_q`.
    pub limits: &'a [f64],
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
    let near = t.abs().lt(V::splat(t.0, 1.0));
    if all(t.0, near) {
        return series;
    }
    let direct = (V::splat(t.0, 1.0) - sinc) / x;
    V::select(near, series, direct)
}

/// A pose of lanes: rotation columns and position.
#[derive(Clone, Copy)]
pub(crate) struct PoseV<S: Simd> {
    r: [V3<S>; 3],
    p: V3<S>,
}

/// Scratch for one batch chunk: the group's configurations transposed to lanes (2m values),
/// and a structure-of-arrays image of one group's Jacobian (column-major, 6 values per column,
/// zero in the columns past the point), for the paths without register transposes.
pub(crate) struct Scratch {
    q: Vec<[f64; MAX_LANES]>,
    soa: Vec<[f64; MAX_LANES]>,
}

impl Scratch {
    pub(crate) fn new(spec: &GroupSpec) -> Self {
        Scratch {
            q: vec![[0.0; MAX_LANES]; spec.n_config],
            soa: vec![[0.0; MAX_LANES]; 6 * spec.n_config],
        }
    }
}

/// `qs[j][k]` = q[j] of lane k's configuration (lanes past `count` repeat lane 0).
#[inline(always)]
fn load_q<S: Simd>(s: S, q: &[f64], count: usize, qs: &mut [[f64; MAX_LANES]]) {
    let nq = qs.len();
    let mut done = 0;
    if count == lanes::<S>() && has_transpose4(s) {
        done = nq - nq % 4;
        assert!(q.len() >= 4 * nq);
        let base = q.as_ptr();
        for j in (0..done).step_by(4) {
            // SAFETY: k < 4 and j + 4 ≤ nq: inside q[..4·nq] (asserted)
            let row = |k: usize| unsafe { V::load_ptr(s, base.add(k * nq + j)) };
            let cols = transpose4([row(0), row(1), row(2), row(3)]).unwrap();
            for (i, c) in cols.iter().enumerate() {
                c.store(&mut qs[j + i]);
            }
        }
    }
    if done == nq {
        return;
    }
    for k in 0..lanes::<S>() {
        let lane = if k < count { k } else { 0 };
        for (x, &v) in qs[done..]
            .iter_mut()
            .zip(&q[lane * nq + done..(lane + 1) * nq])
        {
            x[k] = v;
        }
    }
}

/// Lanes whose segment-`i` pair fails `Robot::check_q`'s fast test |q|·max(ℓ, 1) ≤ MAX_ANGLE
/// (or is NaN) are cleared in `ok`.
#[inline(always)]
fn check_pair<S: Simd>(s: S, ok: S::m64s, kappa: V<S>, phi: V<S>, lim: f64) -> S::m64s {
    let max = V::splat(s, MAX_ANGLE);
    s.and_m64s(
        ok,
        s.and_m64s((kappa.abs() * lim).le(max), (phi.abs() * lim).le(max)),
    )
}

/// What the chain walk hands out: the spatial twist columns and the segment-end frames.
///
/// A trait with `#[inline(always)]` methods, not closures: a closure is compiled as a function
/// of its own, and LLVM may leave it out of line, outside pulp's `#[target_feature]` body (one
/// build of the extension ran the forward batch 5× slower so; benchmarks/profiling.md).
trait Sink<S: Simd> {
    /// Column `c` of the spatial Jacobian, [v; ω].
    fn column(&mut self, c: usize, x: [V<S>; 6]);
    /// Frame Σ_f (f = 1 … segments walked).
    fn frame(&mut self, f: usize, t: &PoseV<S>);
}

/// The spatial twist [rv + p × rw; rw] of a column (a function: see [`Sink`] on closures).
#[inline(always)]
fn spatial<S: Simd>(p: V3<S>, rv: V3<S>, rw: V3<S>) -> [V<S>; 6] {
    let v = rv.add(p.cross(rw));
    [v.0[0], v.0[1], v.0[2], rw.0[0], rw.0[1], rw.0[2]]
}

/// c · y, summed as nalgebra's gemv does.
#[inline(always)]
fn dot<S: Simd>(c: &V3<S>, y: [V<S>; 3]) -> V<S> {
    (c.0[0] * y[0] + c.0[1] * y[1]) + c.0[2] * y[2]
}

/// The chain walk over `spec.lens` (eq 16, 39 with E9): `sink.column(c, [v; ω])` gets the
/// spatial twist columns when `TWISTS`, `sink.frame(i + 1, T)` each segment-end frame.
/// Returns the last.
#[inline(always)]
fn walk<S: Simd, const TWISTS: bool>(
    s: S,
    qs: &[[f64; MAX_LANES]],
    spec: &GroupSpec,
    sink: &mut impl Sink<S>,
) -> (PoseV<S>, bool) {
    let mut t = PoseV {
        r: [
            V3::splat(s, [1.0, 0.0, 0.0]),
            V3::splat(s, [0.0, 1.0, 0.0]),
            V3::splat(s, [0.0, 0.0, 1.0]),
        ],
        p: V3::splat(s, [0.0; 3]),
    };
    let zero = V::splat(s, 0.0);
    let mut ok = zero.le(zero);
    let medium = V::splat(s, MEDIUM_LIMIT);
    for (i, &len) in spec.lens.iter().enumerate() {
        let kappa = V::load(s, &qs[2 * i]);
        let phi = V::load(s, &qs[2 * i + 1]);
        // the lane sincos covers |x| < MEDIUM_LIMIT; other groups take the single calls
        ok = check_pair(s, ok, kappa, phi, spec.limits[i]);
        let half = (kappa * len) * 0.5;
        ok = s.and_m64s(ok, s.and_m64s(half.abs().lt(medium), phi.abs().lt(medium)));
        let a = arc(kappa, phi, len);
        let [r0, r1, z] = t.r;
        if TWISTS {
            let p = t.p;
            let e1 = r0.scale(a.c).add(r1.scale(a.s));
            let e2 = r1.scale(a.c).sub(r0.scale(a.s));
            let ca = a.cosc2 * (-len * len);
            let cb = (a.t * (len * len)) * t_minus_sin_over_t3(a.t, a.sinc);
            sink.column(
                2 * i,
                spatial(p, e1.scale(ca).add(z.scale(cb)), e2.scale(V::splat(s, len))),
            );
            let col = match spec.conv {
                Convention::TorsionFree => spatial(
                    p,
                    e2.scale((a.cosc2 * -len) * a.t),
                    z.scale((a.cosc2 * a.t) * a.t).sub(e1.scale(a.t * a.sinc)),
                ),
                Convention::Paper => spatial(p, V3::splat(s, [0.0; 3]), z),
            };
            sink.column(2 * i + 1, col);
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
        sink.frame(i + 1, &t);
    }
    // segments past the point are not walked but checked as the single call does
    for i in spec.lens.len()..spec.limits.len() {
        let (kappa, phi) = (V::load(s, &qs[2 * i]), V::load(s, &qs[2 * i + 1]));
        ok = check_pair(s, ok, kappa, phi, spec.limits[i]);
    }
    (t, all(s, ok))
}

/// Writes each frame of the walk into the row-major 4 × 4 blocks of `count` lanes' outputs
/// (`no` values per lane from `base`; `out` of [`forward_group`] is not used while it lives).
struct FrameSink {
    base: *mut f64,
    no: usize,
    count: usize,
    wide: bool,
}

impl<S: Simd> Sink<S> for FrameSink {
    #[inline(always)]
    fn column(&mut self, _: usize, _: [V<S>; 6]) {}

    #[inline(always)]
    fn frame(&mut self, f: usize, t: &PoseV<S>) {
        // SAFETY: k < count and f ≤ m, so frame f of lane k is inside out[..count·no]
        // (asserted by forward_group)
        let frame_ptr = |k: usize| unsafe { self.base.add(k * self.no + 16 * f) };
        for i in 0..3 {
            let row = [t.r[0].0[i], t.r[1].0[i], t.r[2].0[i], t.p.0[i]];
            if let Some(lane_rows) = transpose4(row).filter(|_| self.wide) {
                // lane k's row i of frame f, written in place
                for (k, v) in lane_rows.iter().enumerate() {
                    // SAFETY: 4·i + 4 ≤ 16, inside frame f of lane k < count = 4
                    unsafe { v.store_ptr(frame_ptr(k).add(4 * i)) };
                }
            } else {
                let mut x = [[0.0; MAX_LANES]; 4];
                for (v, x) in row.iter().zip(&mut x) {
                    v.store(x);
                }
                for k in 0..self.count {
                    for (j, x) in x.iter().enumerate() {
                        // SAFETY: 4·i + j < 16, inside frame f of lane k < count
                        unsafe { *frame_ptr(k).add(4 * i + j) = x[k] };
                    }
                }
            }
        }
        for k in 0..self.count {
            // SAFETY: the last row of frame f of lane k < count
            let last = unsafe { frame_ptr(k).add(12) };
            unsafe { core::ptr::copy_nonoverlapping(IDENTITY[12..].as_ptr(), last, 4) };
        }
    }
}

/// Writes the walk's twist columns into the structure-of-arrays image `soa` (6 per column).
struct SoaSink<'a> {
    soa: &'a mut [[f64; MAX_LANES]],
}

impl<S: Simd> Sink<S> for SoaSink<'_> {
    #[inline(always)]
    fn column(&mut self, c: usize, x: [V<S>; 6]) {
        for (d, v) in self.soa[6 * c..6 * c + 6].iter_mut().zip(x) {
            v.store(d);
        }
    }

    #[inline(always)]
    fn frame(&mut self, _: usize, _: &PoseV<S>) {}
}

const IDENTITY: [f64; 16] = [
    1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];

/// Frames Σ0 … Σm of `count` ≤ lanes configurations `q` into `out` (16·(m+1) each).
/// False when a lane fails the checks of the single call (then `out` is partly written).
#[inline(always)]
pub(crate) fn forward_group<S: Simd>(
    s: S,
    q: &[f64],
    count: usize,
    spec: &GroupSpec,
    scratch: &mut Scratch,
    out: &mut [f64],
) -> bool {
    load_q(s, q, count, &mut scratch.q);
    let no = out.len() / count;
    for o in out.chunks_exact_mut(no) {
        o[..16].copy_from_slice(&IDENTITY);
    }
    let wide = count == lanes::<S>() && has_transpose4(s);
    assert!(out.len() == count * no && no >= 16 * (spec.lens.len() + 1));
    let mut sink = FrameSink {
        base: out.as_mut_ptr(),
        no,
        count,
        wide,
    };
    let (_, ok) = walk::<S, false>(s, &scratch.q, spec, &mut sink);
    ok
}

/// The 6 × 2m Jacobians of `count` ≤ lanes configurations (row-major, 12m each), of the
/// frame at the end of `spec.lens`. False when a lane fails the checks of the single call
/// (then `out` is partly written).
#[inline(always)]
pub(crate) fn jacobian_group<S: Simd>(
    s: S,
    q: &[f64],
    count: usize,
    spec: &GroupSpec,
    scratch: &mut Scratch,
    out: &mut [f64],
) -> bool {
    load_q(s, q, count, &mut scratch.q);
    let mut sink = SoaSink {
        soa: &mut scratch.soa,
    };
    let (t, ok) = walk::<S, true>(s, &scratch.q, spec, &mut sink);
    let soa = &mut scratch.soa;
    let n = spec.n_config;
    let cols = 2 * spec.lens.len();
    let mut done = 0;
    if count == lanes::<S>() && has_transpose4(s) {
        // four columns at a time: per row, a 4 × 4 transpose gives each lane's 4 values
        done = cols - cols % 4;
        assert!(out.len() >= 4 * 6 * n && done <= n);
        let base = out.as_mut_ptr();
        for c in (0..done).step_by(4) {
            let x = [
                column(s, spec.kind, soa, c, &t),
                column(s, spec.kind, soa, c + 1, &t),
                column(s, spec.kind, soa, c + 2, &t),
                column(s, spec.kind, soa, c + 3, &t),
            ];
            for (r, &a) in x[0].iter().enumerate() {
                let lane_rows = transpose4([a, x[1][r], x[2][r], x[3][r]]).unwrap();
                for (k, v) in lane_rows.iter().enumerate() {
                    // SAFETY: k < 4, r < 6 and c + 4 ≤ n: inside out[..24n] (asserted)
                    unsafe { v.store_ptr(base.add(k * 6 * n + r * n + c)) };
                }
            }
        }
    }
    for c in done..cols {
        let x = column(s, spec.kind, soa, c, &t);
        for (d, v) in soa[6 * c..6 * c + 6].iter_mut().zip(x) {
            v.store(d);
        }
    }
    if done == n {
        return ok;
    }
    // the rest, lane by lane (columns past the point are zero in `soa`)
    for (k, o) in out.chunks_exact_mut(6 * n).take(count).enumerate() {
        for (r, row) in o.chunks_exact_mut(n).enumerate() {
            for (c, v) in row.iter_mut().enumerate().skip(done) {
                *v = soa[6 * c + r][k];
            }
        }
    }
    ok
}

/// Column `c` of the image `soa` as a column of `kind`.
#[inline(always)]
fn column<S: Simd>(
    s: S,
    kind: JacobianKind,
    soa: &[[f64; MAX_LANES]],
    c: usize,
    t: &PoseV<S>,
) -> [V<S>; 6] {
    let x = &soa[6 * c..6 * c + 6];
    let x = [
        V::load(s, &x[0]),
        V::load(s, &x[1]),
        V::load(s, &x[2]),
        V::load(s, &x[3]),
        V::load(s, &x[4]),
        V::load(s, &x[5]),
    ];
    if kind == JacobianKind::Spatial {
        x
    } else {
        to_kind(kind, x, t)
    }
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
