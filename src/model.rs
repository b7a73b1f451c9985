//! The robot model: segments, conventions and the per-segment constant-curvature geometry.
//!
//! Units are SI throughout: metres, 1/m, radians.

use crate::error::{Error, Result};
use crate::special::t_minus_sin_over_t3_with_sinc;
use nalgebra::{Matrix3, Vector3, Vector6};
use std::f64::consts::PI;

/// Frame convention of the segment transforms (ERRATA E17).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Convention {
    /// T = [Rz(φ)·Ry(θ)·Rz(−φ), p]: the parallel-transported (physical disk) frame. Default.
    TorsionFree,
    /// The paper's eq (5), (14): T = [Rz(φ)·Ry(θ), p], i.e. T_tf·Rz(φ).
    Paper,
}

impl Convention {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "torsion_free" => Ok(Self::TorsionFree),
            "paper" => Ok(Self::Paper),
            _ => Err(Error::Choice {
                arg: "convention",
                got: s.into(),
                expected: "'torsion_free', 'paper'",
            }),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::TorsionFree => "torsion_free",
            Self::Paper => "paper",
        }
    }

    /// q = [κ1, φ1, …] in this convention → the torsion-free (physical) [κ1, ψ1, …] in place:
    /// the paper's relative roll angles add up to absolute bending directions,
    /// ψ_i = φ_1 + … + φ_i (ERRATA E17). No wrapping; torsion-free q is left as it is.
    pub fn to_torsion_free(self, q: &mut [f64]) {
        if self == Self::Paper {
            let mut psi = 0.0;
            for pair in q.chunks_exact_mut(2) {
                psi += pair[1];
                pair[1] = psi;
            }
        }
    }

    /// Torsion-free [κ1, ψ1, …] → q = [κ1, φ1, …] in this convention, in place: paper
    /// φ_i = ψ_i − ψ_j with j the closest bent segment before i (ψ_0 = 0). Every angle is
    /// wrapped to (−π, π] ([`wrap_angle`]); a straight segment (κ = 0) gets φ = 0 and leaves the
    /// running direction unchanged. The inverse of [`Convention::to_torsion_free`] up to the
    /// wrap and the straight segments' angles.
    pub fn from_torsion_free(self, q: &mut [f64]) {
        let mut prev = 0.0;
        for pair in q.chunks_exact_mut(2) {
            if pair[0] == 0.0 {
                pair[1] = 0.0;
                continue;
            }
            let psi = pair[1];
            pair[1] = match self {
                Self::TorsionFree => wrap_angle(psi),
                Self::Paper => wrap_angle(psi - prev),
            };
            prev = psi;
        }
    }
}

/// The angle `a` (rad) wrapped to (−π, π], the range of [`phi_of`]: returned unchanged when
/// already inside, so that an in-range angle round-trips exactly.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let w = (a + PI).rem_euclid(2.0 * PI) - PI; // [−π, π) up to rounding
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

/// Layout of the configuration vector q (2 entries per segment).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Coordinates {
    /// q = [κ1, φ1, κ2, φ2, …] (1/m, rad).
    KappaPhi,
    /// q = [κx1, κy1, …] with κx = κ cos φ, κy = κ sin φ (1/m). Singularity-free at κ = 0.
    Curvature,
}

impl Coordinates {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "kappa_phi" => Ok(Self::KappaPhi),
            "curvature" => Ok(Self::Curvature),
            _ => Err(Error::Choice {
                arg: "coordinates",
                got: s.into(),
                expected: "'kappa_phi', 'curvature'",
            }),
        }
    }
}

/// What a tip task matches (DCM step, planner, IK).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Task {
    /// ẋ = ṗ_m (3 values).
    Position,
    /// ẋ = [ṗ_m; ω_m] (6 values), base-frame components.
    Pose,
}

impl Task {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "position" => Ok(Self::Position),
            "pose" => Ok(Self::Pose),
            _ => Err(Error::Choice {
                arg: "task",
                got: s.into(),
                expected: "'position', 'pose'",
            }),
        }
    }
    /// Number of task rows.
    pub fn rows(self) -> usize {
        match self {
            Self::Position => 3,
            Self::Pose => 6,
        }
    }
}

/// Which twist a Jacobian returns; rows are always [v; ω].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JacobianKind {
    /// (Ṫ T⁻¹)∨, the paper's eq (33)–(37), (49), (54).
    Spatial,
    /// (T⁻¹ Ṫ)∨, in the moving frame.
    Body,
    /// [ṗ; ω] with both in base-frame components (ERRATA E12, E16).
    Hybrid,
}

impl JacobianKind {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "spatial" => Ok(Self::Spatial),
            "body" => Ok(Self::Body),
            "hybrid" => Ok(Self::Hybrid),
            _ => Err(Error::Choice {
                arg: "kind",
                got: s.into(),
                expected: "'spatial', 'body', 'hybrid'",
            }),
        }
    }
}

/// Which length a tendon length means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reference {
    /// The length inside the tendon's own (terminating) segment: the paper's q_{i−1}.
    Segment,
    /// From the robot's base disk to the termination disk, through every proximal segment.
    Base,
}

impl Reference {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "segment" => Ok(Self::Segment),
            "base" => Ok(Self::Base),
            _ => Err(Error::Choice {
                arg: "reference",
                got: s.into(),
                expected: "'segment', 'base'",
            }),
        }
    }
}

/// One constant-curvature segment and its tendon routing. Built by [`Segment::new`] (and
/// [`Segment::with_stroke`], [`Segment::with_max_bend`]), which validate every value; the
/// fields are read through accessors of the same names, so that the values derived from
/// them (hole angles, tendon directions, the fit pseudo-inverse) cannot fall out of step.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Backbone arc length ℓ (m), inextensible.
    length: f64,
    /// Radius R of the tendon holes (m).
    tendon_radius: f64,
    /// Hole angles β_j in the base disk, from x about z (rad), as given (any turn: the model
    /// uses [`Segment::hole_angles`], the same angles mod 2π).
    tendon_angles: Vec<f64>,
    /// Number of spacer disks (gaps of ℓ/n); `None` is the continuous-arc tendon law.
    disks: Option<usize>,
    /// Outer radius for collision checks (m).
    radius: Option<f64>,
    /// Largest |κ| allowed to the planner (1/m).
    max_curvature: Option<f64>,
    /// Stroke range (lo, hi) of this segment's tendons (m): the allowed change of each one's
    /// base-referenced length from its straight-robot value, lo ≤ 0 ≤ hi. `None`: unlimited.
    stroke: Option<(f64, f64)>,
    /// Largest bend angle |κℓ| (rad) allowed to IK, `workspace` and the planner; default
    /// [`DEFAULT_MAX_BEND`] = π, so that no segment curls beyond a half turn (a loop).
    max_bend: f64,
    /// β_j mod 2π, in [0, 2π): the angles the model computes with.
    hole_angles: Vec<f64>,
    /// (cos β_j, sin β_j), precomputed.
    tendon_dirs: Vec<(f64, f64)>,
    /// Pseudo-inverse of the fit matrix M = [1, −cos β_j, −sin β_j] (3 × n, row-major).
    fit_pinv: Vec<f64>,
}

/// Default bend-angle limit |κℓ| of a segment (rad): a half turn.
pub const DEFAULT_MAX_BEND: f64 = PI;

/// Largest |β| accepted as a hole angle (rad): a larger value can only be in degrees, since
/// a hole pattern offset + 2πj/n with its offset in [0, 2π) stays below 4π.
pub const MAX_HOLE_ANGLE: f64 = 4.0 * PI;

impl Segment {
    /// The paper's eq (18) placement: holes at 3π/2, 5π/6 and π/6 (ERRATA C.3).
    pub fn default_angles() -> Vec<f64> {
        vec![1.5 * PI, 5.0 * PI / 6.0, PI / 6.0]
    }

    pub fn new(
        length: f64,
        tendon_radius: f64,
        tendon_angles: Option<Vec<f64>>,
        disks: Option<usize>,
        radius: Option<f64>,
        max_curvature: Option<f64>,
    ) -> Result<Self> {
        positive("length", length)?;
        positive("tendon_radius", tendon_radius)?;
        if let Some(r) = radius {
            positive("radius", r)?;
        }
        if let Some(k) = max_curvature {
            positive("max_curvature", k)?;
        }
        if disks == Some(0) {
            return Err(Error::Domain {
                arg: "disks",
                reason: "must be a positive integer or None".into(),
            });
        }
        let angles = tendon_angles.unwrap_or_else(Self::default_angles);
        check_angles(&angles)?;
        if let Some(r) = radius {
            // the disks must hold the holes (the MJCF export needs radius ≥ hole radius)
            if r < tendon_radius {
                return Err(Error::Domain {
                    arg: "radius",
                    reason: format!(
                        "the outer radius {r} m is smaller than the tendon-hole radius \
                         {tendon_radius} m: the disks would not hold the holes"
                    ),
                });
            }
        }
        let hole_angles: Vec<f64> = angles.iter().map(|&a| wrap_hole_angle(a)).collect();
        let fit_pinv = fit_pseudo_inverse(&hole_angles)?;
        let tendon_dirs = hole_angles.iter().map(|a| (a.cos(), a.sin())).collect();
        Ok(Self {
            hole_angles,
            tendon_dirs,
            length,
            tendon_radius,
            tendon_angles: angles,
            disks,
            radius,
            max_curvature,
            stroke: None,
            max_bend: DEFAULT_MAX_BEND,
            fit_pinv,
        })
    }

    /// The same segment with a tendon stroke range (lo, hi) in m, lo ≤ 0 ≤ hi, lo < hi.
    pub fn with_stroke(mut self, lo: f64, hi: f64) -> Result<Self> {
        if !(lo.is_finite() && hi.is_finite() && lo <= 0.0 && hi >= 0.0 && lo < hi) {
            return Err(Error::Domain {
                arg: "stroke",
                reason: format!(
                    "expected (lo, hi) in m with lo ≤ 0 ≤ hi and lo < hi: the allowed change of \
                     a tendon's base-referenced length from the straight robot; got ({lo}, {hi})"
                ),
            });
        }
        self.stroke = Some((lo, hi));
        Ok(self)
    }

    /// The same segment with a bend-angle limit |κℓ| ≤ `max_bend` (rad), 0 < max_bend ≤ 2π.
    pub fn with_max_bend(mut self, max_bend: f64) -> Result<Self> {
        if !(max_bend.is_finite() && max_bend > 0.0 && max_bend <= 2.0 * PI) {
            return Err(Error::Domain {
                arg: "max_bend",
                reason: format!(
                    "expected a bend angle |κℓ| in rad with 0 < max_bend ≤ 2π, got {max_bend}"
                ),
            });
        }
        self.max_bend = max_bend;
        Ok(self)
    }

    /// The segment's declared curvature limit (1/m): min(max_curvature, max_bend/ℓ). The
    /// tendons' physical limit κR < 1 comes on top in
    /// [`Robot::curvature_limits`](crate::robot::Robot::curvature_limits), which also counts
    /// the distal tendons.
    pub fn curvature_limit(&self) -> f64 {
        let bend = self.max_bend / self.length;
        self.max_curvature.map_or(bend, |k| k.min(bend))
    }

    /// Backbone arc length ℓ (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Radius R of the tendon holes (m).
    pub fn tendon_radius(&self) -> f64 {
        self.tendon_radius
    }

    /// Hole angles β_j as given (rad); the model uses [`Self::hole_angles`].
    pub fn tendon_angles(&self) -> &[f64] {
        &self.tendon_angles
    }

    /// Number of spacer disks; `None` is the continuous-arc tendon law.
    pub fn disks(&self) -> Option<usize> {
        self.disks
    }

    /// Outer radius for collision checks (m).
    pub fn radius(&self) -> Option<f64> {
        self.radius
    }

    /// Largest |κ| allowed to the planner (1/m).
    pub fn max_curvature(&self) -> Option<f64> {
        self.max_curvature
    }

    /// Stroke range (lo, hi) of this segment's tendons (m); `None`: unlimited.
    pub fn stroke(&self) -> Option<(f64, f64)> {
        self.stroke
    }

    /// Largest bend angle |κℓ| (rad).
    pub fn max_bend(&self) -> f64 {
        self.max_bend
    }

    pub fn n_tendons(&self) -> usize {
        self.tendon_angles.len()
    }

    /// The hole angles β_j mod 2π, in [0, 2π) (rad): `tendon_angles` as the model uses them.
    pub fn hole_angles(&self) -> &[f64] {
        &self.hole_angles
    }

    /// (cos β_j, sin β_j) of each tendon hole.
    pub fn tendon_directions(&self) -> &[(f64, f64)] {
        &self.tendon_dirs
    }

    /// Row `r` (0: offset, 1: cos, 2: sin) of the fit pseudo-inverse.
    pub(crate) fn fit_row(&self, r: usize) -> &[f64] {
        let n = self.n_tendons();
        &self.fit_pinv[r * n..(r + 1) * n]
    }
}

/// β mod 2π in [0, 2π); an angle already in [0, 2π) is kept bit for bit.
fn wrap_hole_angle(a: f64) -> f64 {
    if (0.0..2.0 * PI).contains(&a) {
        a
    } else {
        let w = a.rem_euclid(2.0 * PI);
        // rem_euclid may round up to 2π itself for a tiny negative angle
        if w >= 2.0 * PI {
            0.0
        } else {
            w
        }
    }
}

/// Whether hole angles can only be degrees: some |β| above 4π (no radian pattern
/// offset + 2πj/n with the offset in [0, 2π) reaches it), or every β a whole multiple of 5
/// with the largest |β| above 2π (0, 5, 10, …: whole numbers, which steps of 2π/n never are).
fn only_degrees(angles: &[f64]) -> bool {
    let largest = angles.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
    let fives = angles.iter().all(|a| (a / 5.0).fract() == 0.0);
    largest > MAX_HOLE_ANGLE || (fives && largest > 2.0 * PI)
}

/// Hole angles: finite, at least three, and no two at the same angle mod 2π (two tendons
/// cannot share a hole). Any turn is accepted in rad (offset + 2πj/n reaches up to 4π),
/// except a pattern that can only be degrees ([`only_degrees`]).
fn check_angles(angles: &[f64]) -> Result<()> {
    crate::error::check_finite("tendon_angles", angles)?;
    if angles.len() < 3 {
        return Err(Error::Shape {
            arg: "tendon_angles",
            expected: "(n,) with n >= 3".into(),
            got: format!("({},)", angles.len()),
        });
    }
    if only_degrees(angles) {
        return Err(Error::Domain {
            arg: "tendon_angles",
            reason: format!(
                "hole angles {angles:?} look like degrees (an angle above 4π, or whole multiples \
                 of 5 beyond 2π): give radians, e.g. np.deg2rad"
            ),
        });
    }
    for (i, a) in angles.iter().enumerate() {
        for (j, b) in angles.iter().enumerate().skip(i + 1) {
            // distance on the circle, in rad
            let d = (a - b).rem_euclid(2.0 * PI);
            if d.min(2.0 * PI - d) < 1e-9 {
                return Err(Error::Domain {
                    arg: "tendon_angles",
                    reason: format!(
                        "holes {} and {} are at the same angle mod 2π ({a} and {b} rad); each \
                         tendon needs its own hole",
                        i + 1,
                        j + 1
                    ),
                });
            }
        }
    }
    Ok(())
}

fn positive(arg: &'static str, x: f64) -> Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(Error::Domain {
            arg,
            reason: format!("must be a finite positive number (SI units), got {x}"),
        })
    }
}

/// (MᵀM)⁻¹Mᵀ for the tendon fit L_j = a − b cos β_j − c sin β_j (generalised eq 26, 31).
fn fit_pseudo_inverse(angles: &[f64]) -> Result<Vec<f64>> {
    let n = angles.len();
    let m = nalgebra::DMatrix::from_fn(n, 3, |j, k| match k {
        0 => 1.0,
        1 => -angles[j].cos(),
        _ => -angles[j].sin(),
    });
    let mtm = m.transpose() * &m;
    // Holes that are not at three or more distinct angles make MᵀM singular.
    let det = mtm.determinant();
    let scale = (n as f64).powi(3);
    let inv = if det.abs() > 1e-9 * scale {
        mtm.try_inverse()
    } else {
        None
    };
    let inv = inv.ok_or_else(|| Error::Domain {
        arg: "tendon_angles",
        reason: "need at least three distinct hole angles (mod 2π)".into(),
    })?;
    let p = inv * m.transpose();
    let mut out = vec![0.0; 3 * n];
    for r in 0..3 {
        for j in 0..n {
            out[r * n + j] = p[(r, j)];
        }
    }
    Ok(out)
}

/// Everything one segment's formulas need at one configuration, over an arc length `len`
/// (ℓ for the whole segment, less for an interior point). All quantities are smooth at κ = 0.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Arc {
    /// Arc length of this piece (m).
    pub len: f64,
    /// κx, κy (1/m).
    pub kx: f64,
    pub ky: f64,
    /// cos φ, sin φ of the bending direction (φ = 0 at κ = 0, ERRATA E4).
    pub c: f64,
    pub s: f64,
    /// Signed curvature κ as given (kappa_phi) or |κ| (curvature coordinates).
    pub kappa: f64,
    /// t = κ·len, sinc(t), (1 − cos t)/t² and cos t.
    pub t: f64,
    pub sinc: f64,
    pub cosc2: f64,
    pub cos_t: f64,
}

impl Arc {
    /// From (κ, φ) given by cos/sin of φ.
    #[inline]
    pub fn new(kappa: f64, c: f64, s: f64, len: f64) -> Self {
        let t = kappa * len;
        // libm (musl's kernels), its |x| ≤ π/4 branch inlined: fewer instructions than glibc's
        let (sh, ch) = crate::simd::sincos_f64(0.5 * t);
        // sinc(t/2) from the same sine (no second trig call)
        // below |t/2| = 1e-8, sinc(t/2) = 1 − (t/2)²/6 is 1 in f64 (and t/2 may underflow)
        let sinc_half = if (0.5 * t).abs() < 1e-8 {
            1.0
        } else {
            sh / (0.5 * t)
        };
        Self {
            len,
            kx: kappa * c,
            ky: kappa * s,
            c,
            s,
            kappa,
            t,
            sinc: sinc_half * ch,
            cosc2: 0.5 * sinc_half * sinc_half,
            cos_t: ch * ch - sh * sh,
        }
    }

    /// From a configuration pair in the given coordinates.
    #[inline(always)]
    pub fn from_pair(a: f64, b: f64, coords: Coordinates, len: f64) -> Self {
        match coords {
            Coordinates::KappaPhi => {
                let (s, c) = sincos_phi(b);
                Self::new(a, c, s, len)
            }
            Coordinates::Curvature => {
                // sqrt of the squares unless they could over- or underflow (hypot is slower)
                let big = a.abs().max(b.abs());
                let kappa = if big > 1e-150 && big < 1e150 {
                    (a * a + b * b).sqrt()
                } else {
                    a.hypot(b)
                };
                let (c, s) = if kappa > 0.0 {
                    (a / kappa, b / kappa)
                } else {
                    (1.0, 0.0)
                };
                let mut arc = Self::new(kappa, c, s, len);
                // keep κx, κy exactly as given
                arc.kx = a;
                arc.ky = b;
                arc
            }
        }
    }

    /// Rotation of the torsion-free frame, Rz(φ)Ry(t)Rz(−φ) (D1), written in ax = len·κx,
    /// ay = len·κy so that it is analytic at κ = 0.
    #[inline]
    pub fn rotation_tf(&self) -> Matrix3<f64> {
        let (ax, ay) = (self.len * self.kx, self.len * self.ky);
        let (cc, sn) = (self.cosc2, self.sinc);
        Matrix3::new(
            1.0 - cc * ax * ax,
            -cc * ax * ay,
            sn * ax,
            -cc * ax * ay,
            1.0 - cc * ay * ay,
            sn * ay,
            -sn * ax,
            -sn * ay,
            self.cos_t,
        )
    }

    /// Position of the arc's end, eq (15) in robust form (ERRATA E3):
    /// ℓ·[C·ax, C·ay, sinc t] with C = (1 − cos t)/t².
    #[inline]
    pub fn position(&self) -> Vector3<f64> {
        let l = self.len;
        Vector3::new(
            l * l * self.cosc2 * self.kx,
            l * l * self.cosc2 * self.ky,
            l * self.sinc,
        )
    }

    /// Local spatial twist columns (∂T/∂κx·T⁻¹)∨ and (∂T/∂κy·T⁻¹)∨ of the torsion-free arc, in
    /// the arc's base frame, rows [v; ω]. Derived from (49) (ERRATA E12) by the chain rule
    /// κ = |κ|, φ = atan2(κy, κx); every 1/κ cancels analytically.
    #[inline]
    pub fn twist_curvature(&self) -> (Vector6<f64>, Vector6<f64>) {
        let l = self.len;
        let (ax, ay) = (l * self.kx, l * self.ky);
        let (cc, f) = (self.cosc2, t_minus_sin_over_t3_with_sinc(self.t, self.sinc));
        let jx = Vector6::new(
            -l * l * cc,
            0.0,
            l * l * f * ax,
            -l * f * ax * ay,
            l * (1.0 - f * ay * ay),
            -l * cc * ay,
        );
        let jy = Vector6::new(
            0.0,
            -l * l * cc,
            l * l * f * ay,
            -l * (1.0 - f * ax * ax),
            l * f * ax * ay,
            l * cc * ax,
        );
        (jx, jy)
    }

    /// The two local spatial twist columns (∂T/∂κx·T⁻¹)∨, (∂T/∂κy·T⁻¹)∨ in curvature
    /// coordinates, in the arc's base frame, rows [v; ω]. The (κ, φ) columns are rotated into
    /// the base frame directly in `Robot::visit_chain`.
    pub fn twist_curvature_coords(&self, conv: Convention) -> Result<(Vector6<f64>, Vector6<f64>)> {
        if conv == Convention::TorsionFree {
            return Ok(self.twist_curvature());
        }
        // 1/κ overflows below ~1e-308; a bend this small is κ = 0 for the frame
        if self.kappa < 1e-150 {
            return Err(Error::Domain {
                arg: "q",
                reason: "the paper-convention frame is not differentiable in curvature \
                         coordinates at κ = 0 (ERRATA E17.2); use convention='torsion_free' \
                         or coordinates='kappa_phi'"
                    .into(),
            });
        }
        // ∂/∂κx = c ∂/∂κ − (s/κ) ∂/∂φ, ∂/∂κy = s ∂/∂κ + (c/κ) ∂/∂φ with (49)'s κ column
        // [c·a, s·a, b, −ℓs, ℓc, 0] (a = −ℓ²C, b = ℓ²·t·(t − sin t)/t³) and the paper frame's
        // φ column e3, a pure rotation about z
        let l = self.len;
        let (c, s) = (self.c, self.s);
        let a = -l * l * self.cosc2;
        let b = l * l * self.t * t_minus_sin_over_t3_with_sinc(self.t, self.sinc);
        let jk = Vector6::new(c * a, s * a, b, -l * s, l * c, 0.0);
        let ez = Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let inv = 1.0 / self.kappa;
        Ok((jk * c - ez * (s * inv), jk * s + ez * (c * inv)))
    }
}

/// (sin φ, cos φ). For |φ| ≤ π from libm's sincos of φ/4, which always takes its direct
/// path (|φ/4| ≤ π/4: no range reduction, no quadrant switch, whose branches a batch of random
/// φ mispredicts), and two double-angle steps: sin 2a = 2 sin a cos a, cos 2a =
/// (cos a − sin a)(cos a + sin a). The steps cost a few ulp (at most 3 ε from libm's sincos,
/// |sin² + cos² − 1| ≤ 6.6 ε, measured over 2·10⁵ angles in `core_tests`);
/// larger |φ| go to libm's sincos directly.
#[inline]
pub(crate) fn sincos_phi(phi: f64) -> (f64, f64) {
    if phi.abs() <= PI {
        let (s, c) = crate::simd::sincos_f64(0.25 * phi);
        let (s, c) = (2.0 * s * c, (c - s) * (c + s));
        (2.0 * s * c, (c - s) * (c + s))
    } else {
        crate::simd::sincos_f64(phi)
    }
}

/// (κx, κy) → (κ, φ) with κ ≥ 0, φ = [`phi_of`] and φ = 0 at κ = 0 (ERRATA E4).
#[inline]
pub fn kappa_phi_of(kx: f64, ky: f64) -> (f64, f64) {
    let k = kx.hypot(ky);
    (k, if k > 0.0 { phi_of(kx, ky) } else { 0.0 })
}

/// The curvature vector [κx1, κy1, …] → [κ1, φ1, …] in place ([`kappa_phi_of`] per pair).
pub fn to_kappa_phi(q: &mut [f64]) {
    for pair in q.chunks_exact_mut(2) {
        (pair[0], pair[1]) = kappa_phi_of(pair[0], pair[1]);
    }
}

/// q in `coords` → curvature-vector coordinates.
pub(crate) fn to_curvature(q: &[f64], coords: Coordinates, out: &mut [f64]) {
    match coords {
        Coordinates::Curvature => out.copy_from_slice(q),
        Coordinates::KappaPhi => {
            for (o, p) in out.chunks_exact_mut(2).zip(q.chunks_exact(2)) {
                let (s, c) = sincos_phi(p[1]);
                o[0] = p[0] * c;
                o[1] = p[0] * s;
            }
        }
    }
}

/// φ = atan2(κy, κx) in (−π, π] (atan2 gives −π for κy = −0).
#[inline]
pub fn phi_of(kx: f64, ky: f64) -> f64 {
    let phi = ky.atan2(kx);
    if phi == -PI {
        PI
    } else {
        phi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_range_is_half_open_at_minus_pi() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(3.0 * PI), PI);
        assert_eq!(wrap_angle(-3.0 * PI), PI);
        assert_eq!(wrap_angle(0.25), 0.25);
        assert_eq!(wrap_angle(-PI + 1e-12), -PI + 1e-12);
        for a in [-7.0, -4.0, -3.2, 3.2, 4.0, 7.0, 100.0] {
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            let turns = (a - w) / (2.0 * PI);
            assert!((turns - turns.round()).abs() < 1e-12, "{a} -> {w}");
        }
        assert!(wrap_angle(f64::NAN).is_nan());
    }

    #[test]
    fn convention_conversion_round_trips() {
        let q = [2.0, 0.4, 3.0, 3.0, 0.0, 1.0, 1.5, -2.5];
        let mut tf = q;
        Convention::Paper.to_torsion_free(&mut tf);
        assert_eq!(tf[1], 0.4);
        assert!((tf[3] - 3.4).abs() < 1e-15 && (tf[7] - 1.9).abs() < 1e-15);
        let mut back = tf;
        Convention::Paper.from_torsion_free(&mut back);
        // segment 2: ψ2 − ψ1 = 3.0 in range; straight segment 3 → φ = 0, and segment 4
        // is measured from segment 2: 1.9 − 3.4
        let want = [2.0, 0.4, 3.0, 3.0, 0.0, 0.0, 1.5, 1.9 - 3.4];
        for (a, b) in back.iter().zip(want) {
            assert!((a - b).abs() < 1e-14, "{back:?}");
        }
        // the paper angles re-accumulate to the same directions of the bent segments
        let mut again = back;
        Convention::Paper.to_torsion_free(&mut again);
        for i in [0, 1, 3] {
            assert!((again[2 * i + 1] - tf[2 * i + 1]).abs() < 1e-14);
        }
        // ±π: a relative angle of exactly −π comes out as +π
        let mut q = [1.0, 0.5, 1.0, 0.5 - PI];
        Convention::Paper.from_torsion_free(&mut q);
        assert_eq!(q[3], PI);
        let mut q = [1.0, -PI, 0.0, 2.0];
        Convention::TorsionFree.from_torsion_free(&mut q);
        assert_eq!(q, [1.0, PI, 0.0, 0.0]);
        let mut q = [1.0, 5.0];
        Convention::TorsionFree.to_torsion_free(&mut q);
        assert_eq!(q, [1.0, 5.0]);
    }

    fn seg(angles: Vec<f64>) -> Result<Segment> {
        Segment::new(0.1, 0.008, Some(angles), None, None, None)
    }

    #[test]
    fn hole_angles_in_degrees_or_shared_are_refused() {
        let degrees = seg(vec![0.0, 90.0, 180.0, 270.0]).unwrap_err();
        assert!(
            matches!(&degrees, Error::Domain { arg: "tendon_angles", reason }
            if reason.contains("deg2rad"))
        );
        for angles in [vec![0.0, 2.0, 4.0, 2.0 * PI], vec![-PI, 1.0, 2.0, PI]] {
            let e = seg(angles).unwrap_err();
            assert!(matches!(&e, Error::Domain { arg: "tendon_angles", reason }
                if reason.contains("same angle")));
        }
        assert!(seg(vec![0.0, 2.0, 4.0, 6.0]).is_ok());
        assert!(seg(vec![-2.0 * PI, 1.0, 2.0]).is_ok());
    }

    #[test]
    fn hole_angles_beyond_a_turn_are_radians_wrapped_for_the_model() {
        let refused = |a: Vec<f64>| {
            matches!(seg(a), Err(Error::Domain { arg: "tendon_angles", reason })
                if reason.contains("deg2rad"))
        };
        // only degrees: above 4π, or whole multiples of 5 beyond 2π
        assert!(refused(vec![0.0, 2.0, 4.0 * PI + 1e-9]));
        assert!(refused(vec![0.0, 5.0, 10.0]));
        assert!(refused(vec![-10.0, 0.0, 5.0]));
        // radians: below 4π and not all multiples of 5, or multiples of 5 within 2π
        assert!(seg(vec![1.0, 2.0, 4.0 * PI - 1e-9]).is_ok());
        assert!(seg(vec![0.0, 5.0, 11.0]).is_ok());
        assert!(seg(vec![0.0, 5.0, 6.0]).is_ok());
        assert!(seg(vec![-7.0, 0.0, 1.0]).is_ok());
        // π + 2πj/4: the model uses the angles mod 2π, tendon_angles keeps them as given
        let given: Vec<f64> = (0..4).map(|j| PI + 2.0 * PI * j as f64 / 4.0).collect();
        let s = seg(given.clone()).unwrap();
        assert_eq!(s.tendon_angles, given);
        let wrapped = seg(given.iter().map(|a| a.rem_euclid(2.0 * PI)).collect()).unwrap();
        assert_eq!(s.hole_angles(), wrapped.hole_angles());
        assert_eq!(s.tendon_directions(), wrapped.tendon_directions());
        assert!(s.hole_angles().iter().all(|a| (0.0..2.0 * PI).contains(a)));
        assert_eq!(wrap_hole_angle(-1e-300), 0.0);
        assert_eq!(wrap_hole_angle(1.5), 1.5);
    }

    #[test]
    fn radius_must_hold_the_holes() {
        let e = Segment::new(0.1, 0.008, None, None, Some(0.004), None).unwrap_err();
        assert!(matches!(e, Error::Domain { arg: "radius", .. }));
        assert!(Segment::new(0.1, 0.008, None, None, Some(0.008), None).is_ok());
    }

    #[test]
    fn bend_limit_and_curvature_limit() {
        let s = Segment::new(0.2, 0.01, None, None, None, None).unwrap();
        assert_eq!(s.max_bend, PI);
        assert!((s.curvature_limit() - PI / 0.2).abs() < 1e-12);
        let s = s.with_max_bend(1.0).unwrap();
        assert!((s.curvature_limit() - 5.0).abs() < 1e-12);
        let s = Segment::new(0.2, 0.01, None, None, None, Some(3.0)).unwrap();
        assert_eq!(s.curvature_limit(), 3.0);
        for bad in [0.0, -1.0, 7.0, f64::NAN] {
            assert!(matches!(
                s.clone().with_max_bend(bad),
                Err(Error::Domain {
                    arg: "max_bend",
                    ..
                })
            ));
        }
    }
}
