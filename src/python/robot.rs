//! `Segment` and `Robot` classes.

use super::convert::{
    core_err, guarded, input, int_arg, map_items_batched, map_items_into, opt_int_arg, opt_real,
    real, shape_error, value_error,
};
use super::options::{Tolerance, Wrap};
use crate::{Convention, Coordinates, JacobianKind, Point, Reference, Robot, Segment};
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};

/// One constant-curvature segment of a tendon-driven continuum robot (SI units).
///
/// Args:
///     length: backbone arc length ℓ in m (inextensible), > 0.
///     tendon_radius: radius R of the tendon holes in m, > 0.
///     tendon_angles: hole angles β_j in rad, from the x axis about z, n ≥ 3 finite values,
///         no two at the same angle mod 2π. Any turn is accepted (offset + 2πj/n may pass
///         2π): the model uses β_j mod 2π, and `tendon_angles` keeps the values given. A
///         pattern that can only be degrees is refused (use np.deg2rad): an angle above 4π in
///         magnitude, or every angle a whole multiple of 5 with the largest above 2π.
///         Default: the paper's eq (18) placement 3π/2, 5π/6, π/6.
///     disks: number of spacer disks (gaps of ℓ/n). When set, tendon lengths follow the
///         straight-chord law between disks (ERRATA E7) instead of continuous arcs.
///     radius: outer radius in m, used for collision checks by the planner; at least the
///         hole radius of every tendon through the segment (the disks hold the holes).
///     max_curvature: the largest |κ| in 1/m that IK, workspace and the planner may command.
///     stroke: (lo, hi) in m, lo ≤ 0 ≤ hi: the allowed change of each of this segment's
///         tendons' base-referenced length from its straight-robot value; the planner
///         saturates the curvature to respect it.
///     max_bend: the largest bend angle |κℓ| in rad (0 < max_bend ≤ 2π, default π: no
///         segment curls beyond a half turn) that IK, workspace and the planner may command.
#[pyclass(frozen, module = "tdcr._core", name = "Segment", eq)]
#[derive(Clone, PartialEq)]
pub struct PySegment {
    pub inner: Segment,
}

#[pymethods]
impl PySegment {
    #[new]
    #[pyo3(signature = (length, tendon_radius, tendon_angles=None, disks=None, radius=None, max_curvature=None, stroke=None, max_bend=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        length: &Bound<'_, PyAny>,
        tendon_radius: &Bound<'_, PyAny>,
        tendon_angles: Option<&Bound<'_, PyAny>>,
        disks: Option<&Bound<'_, PyAny>>,
        radius: Option<&Bound<'_, PyAny>>,
        max_curvature: Option<&Bound<'_, PyAny>>,
        stroke: Option<&Bound<'_, PyAny>>,
        max_bend: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let length = real("length", length)?;
        let tendon_radius = real("tendon_radius", tendon_radius)?;
        let disks = opt_int_arg("disks", disks, 1)?;
        let angles = match tendon_angles.filter(|a| !a.is_none()) {
            None => None,
            Some(a) => {
                let x = input("tendon_angles", a)?;
                if x.shape.len() != 1 {
                    return Err(shape_error("tendon_angles", "(n,) with n >= 3", &x.shape));
                }
                Some(x.data.into_owned())
            }
        };
        let radius = opt_real("radius", radius)?;
        let max_curvature = opt_real("max_curvature", max_curvature)?;
        let stroke = stroke_arg(stroke)?;
        let mut inner = Segment::new(length, tendon_radius, angles, disks, radius, max_curvature)
            .map_err(core_err)?;
        if let Some((lo, hi)) = stroke {
            inner = inner.with_stroke(lo, hi).map_err(core_err)?;
        }
        let max_bend = opt_real("max_bend", max_bend)?.unwrap_or(crate::model::DEFAULT_MAX_BEND);
        inner = inner.with_max_bend(max_bend).map_err(core_err)?;
        Ok(Self { inner })
    }

    /// Backbone arc length ℓ (m).
    #[getter]
    fn length(&self) -> f64 {
        self.inner.length()
    }
    /// Tendon hole radius R (m).
    #[getter]
    fn tendon_radius(&self) -> f64 {
        self.inner.tendon_radius()
    }
    /// Tendon hole angles β_j (rad), as a tuple.
    #[getter]
    fn tendon_angles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.inner.tendon_angles())
    }
    /// Number of spacer disks, or None for the continuous-arc tendon law.
    #[getter]
    fn disks(&self) -> Option<usize> {
        self.inner.disks()
    }
    /// Outer radius (m) for collision checks, or None.
    #[getter]
    fn radius(&self) -> Option<f64> {
        self.inner.radius()
    }
    /// Largest |κ| (1/m) the planner may command, or None.
    #[getter]
    fn max_curvature(&self) -> Option<f64> {
        self.inner.max_curvature()
    }
    /// Stroke range (lo, hi) in m of this segment's tendons, or None (see class doc).
    #[getter]
    fn stroke(&self) -> Option<(f64, f64)> {
        self.inner.stroke()
    }
    /// Largest bend angle |κℓ| (rad) allowed to IK, workspace and the planner (default π).
    #[getter]
    fn max_bend(&self) -> f64 {
        self.inner.max_bend()
    }
    /// The segment's curvature limit (1/m): min(max_curvature, max_bend/length). The tendons'
    /// physical κR < 1 comes on top (``IkResult.curvature_limits`` lists the limits applied).
    fn curvature_limit(&self) -> f64 {
        self.inner.curvature_limit()
    }
    /// Number of tendons that end in this segment.
    #[getter]
    fn n_tendons(&self) -> usize {
        self.inner.n_tendons()
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Segment(length={}, tendon_radius={}, tendon_angles={:?}, disks={}, radius={}, max_curvature={}, stroke={}, max_bend={})",
            s.length(),
            s.tendon_radius(),
            s.tendon_angles(),
            opt(s.disks()),
            opt(s.radius()),
            opt(s.max_curvature()),
            s.stroke().map_or_else(|| "None".to_string(), |(a, b)| format!("({a}, {b})")),
            s.max_bend()
        )
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let s = &slf.get().inner;
        let args = (
            s.length(),
            s.tendon_radius(),
            PyTuple::new(py, s.tendon_angles())?,
            s.disks(),
            s.radius(),
            s.max_curvature(),
            s.stroke(),
            s.max_bend(),
        )
            .into_pyobject(py)?;
        Ok((slf.get_type(), args))
    }
}

/// `stroke`: None or a pair (lo, hi) of real numbers (a tuple, list or array).
fn stroke_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<(f64, f64)>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let not_pair = || {
        PyTypeError::new_err(format!(
            "stroke: expected a pair (lo, hi) of real numbers in m, got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    };
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(not_pair());
    }
    let items = obj
        .try_iter()
        .map_err(|_| not_pair())?
        .take(3)
        .map(|v| real("stroke", &v?))
        .collect::<PyResult<Vec<f64>>>()?;
    match items[..] {
        [lo, hi] => Ok(Some((lo, hi))),
        _ => Err(shape_error(
            "stroke",
            "(2,): a pair (lo, hi)",
            &[items.len()],
        )),
    }
}

fn opt<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map_or_else(|| "None".to_string(), |v| v.to_string())
}

/// An m-segment tendon-driven continuum robot with piecewise constant curvature.
///
/// Immutable: every method takes the configuration q explicitly. q is
/// [κ1, φ1, κ2, φ2, …] (1/m, rad) or, with coordinates="curvature", the curvature vector
/// [κx1, κy1, …] (1/m), κx = κ cos φ, κy = κ sin φ. A leading axis on q (or on tendon
/// lengths) is a batch: the GIL is released and rows are computed in parallel, with results
/// identical to a loop of single calls.
///
/// Args:
///     segments: the segments, base first.
///     convention: "torsion_free" (default): frames Rz(φ)Ry(θ)Rz(−φ), the physical disk
///         frames; "paper": the paper's Rz(φ)Ry(θ) of eq (5), (14) (ERRATA E17).
#[pyclass(frozen, subclass, module = "tdcr._core", name = "Robot")]
pub struct PyRobot {
    pub inner: Robot,
}

/// The frame `point` or the arc length `s` (m) a Jacobian is taken at; default the tip.
#[inline(always)]
fn point_of(
    robot: &Robot,
    point: Option<&Bound<'_, PyAny>>,
    s: Option<&Bound<'_, PyAny>>,
) -> PyResult<Point> {
    let p = match (opt_int_arg("point", point, 0)?, opt_real("s", s)?) {
        (Some(_), Some(_)) => {
            return Err(value_error(
                "point",
                "point, s: give a frame index or an arc length, not both",
            ))
        }
        (Some(k), None) => Point::Frame(k),
        (None, Some(s)) => Point::ArcLength(s),
        (None, None) => Point::Frame(robot.n_segments()),
    };
    robot.locate(p).map_err(core_err)?;
    Ok(p)
}

/// The per-call plumbing shared by the methods: q or tendon lengths in, one array out.
impl PyRobot {
    /// Applies `f` to q (2m,) or to each row of an (N, 2m) batch, into `out` or a new array
    /// of shape `item_shape` (or (N, *item_shape)); see `convert::map_items_into`.
    #[inline]
    fn map_q<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        item_shape: &[usize],
        out: Option<&Bound<'py, PyAny>>,
        f: impl Fn(&[f64], &mut [f64]) -> crate::Result<()> + Sync,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.inner.n_config();
        let what = "2m configuration values";
        map_items_into(q.py(), "q", what, q, n, item_shape, out, f)
    }

    /// [`Self::map_q`] with a core batch kernel: `one` computes a single item, `many` a whole
    /// (N, 2m) batch (run with the GIL released).
    #[inline]
    fn map_q_batched<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        item_shape: &[usize],
        out: Option<&Bound<'py, PyAny>>,
        one: impl Fn(&[f64], &mut [f64]) -> crate::Result<()>,
        many: impl Fn(&[f64], &mut [f64]) -> crate::Result<()> + Sync,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.inner.n_config();
        let what = "2m configuration values";
        map_items_batched(q.py(), "q", what, q, n, item_shape, out, one, many)
    }

    /// [`Self::map_q`] for tendon `lengths` (n_tendons,) or (N, n_tendons).
    #[inline]
    fn map_lengths<'py>(
        &self,
        lengths: &Bound<'py, PyAny>,
        item_shape: &[usize],
        f: impl Fn(&[f64], &mut [f64]) -> crate::Result<()> + Sync,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.inner.n_tendons();
        let what = "one length per tendon";
        map_items_into(
            lengths.py(),
            "lengths",
            what,
            lengths,
            n,
            item_shape,
            None,
            f,
        )
    }
}

#[pymethods]
impl PyRobot {
    #[new]
    #[pyo3(
        signature = (segments, convention=Wrap(Convention::TorsionFree)),
        text_signature = "(segments, convention=\"torsion_free\")"
    )]
    fn new(segments: &Bound<'_, PyAny>, convention: Wrap<Convention>) -> PyResult<Self> {
        let mut segs = Vec::new();
        for (i, item) in segments
            .try_iter()
            .map_err(|_| PyTypeError::new_err("segments: expected a sequence of tdcr.Segment"))?
            .enumerate()
        {
            let item = item?;
            let seg = item.cast::<PySegment>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "segments[{i}]: expected a tdcr.Segment, got {}",
                    item.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_default()
                ))
            })?;
            segs.push(seg.get().inner.clone());
        }
        Robot::new(segs, convention.0)
            .map(|inner| Self { inner })
            .map_err(core_err)
    }

    /// A robot of `n_segments` identical segments (keyword arguments as for Segment).
    #[classmethod]
    #[pyo3(
        signature = (n_segments, length, tendon_radius, *, convention=Wrap(Convention::TorsionFree), tendon_angles=None, disks=None, radius=None, max_curvature=None, stroke=None, max_bend=None),
        text_signature = "($cls, n_segments, length, tendon_radius, *, convention=\"torsion_free\", tendon_angles=None, disks=None, radius=None, max_curvature=None, stroke=None, max_bend=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn uniform<'py>(
        cls: &Bound<'py, PyType>,
        n_segments: &Bound<'py, PyAny>,
        length: &Bound<'py, PyAny>,
        tendon_radius: &Bound<'py, PyAny>,
        convention: Wrap<Convention>,
        tendon_angles: Option<&Bound<'py, PyAny>>,
        disks: Option<&Bound<'py, PyAny>>,
        radius: Option<&Bound<'py, PyAny>>,
        max_curvature: Option<&Bound<'py, PyAny>>,
        stroke: Option<&Bound<'py, PyAny>>,
        max_bend: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n_segments = int_arg("n_segments", n_segments, 1)?;
        let seg = PySegment::new(
            length,
            tendon_radius,
            tendon_angles,
            disks,
            radius,
            max_curvature,
            stroke,
            max_bend,
        )?;
        let py = cls.py();
        let segs = (0..n_segments)
            .map(|_| Py::new(py, seg.clone()))
            .collect::<PyResult<Vec<_>>>()?;
        cls.call1((segs, convention.0.name()))
    }

    /// The segments, base first.
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let segs = self
            .inner
            .segments()
            .iter()
            .map(|s| Py::new(py, PySegment { inner: s.clone() }))
            .collect::<PyResult<Vec<_>>>()?;
        PyTuple::new(py, segs)
    }
    /// Number of segments m.
    #[getter]
    fn n_segments(&self) -> usize {
        self.inner.n_segments()
    }
    /// Length of q: 2m.
    #[getter]
    fn n_config(&self) -> usize {
        self.inner.n_config()
    }
    /// Total number of tendons (segment 1's first).
    #[getter]
    fn n_tendons(&self) -> usize {
        self.inner.n_tendons()
    }
    /// "torsion_free" or "paper".
    #[getter]
    fn convention(&self) -> &'static str {
        self.inner.convention().name()
    }
    /// Sum of the segment lengths (m).
    #[getter]
    fn total_length(&self) -> f64 {
        self.inner.total_length()
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(n_segments={}, n_tendons={}, total_length={}, convention={:?})",
            self.inner.n_segments(),
            self.inner.n_tendons(),
            self.inner.total_length(),
            self.inner.convention().name()
        )
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.get();
        let args = (me.segments(py)?, me.convention()).into_pyobject(py)?;
        Ok((slf.get_type(), args))
    }

    /// Frames Σ0 … Σm (eq 16) as an (m+1, 4, 4) array of homogeneous transforms (m);
    /// index k is the frame at the end of segment k, Σ0 the base (identity).
    ///
    /// out: optional writeable C-contiguous float64 array of the result's shape, written and
    /// returned (no allocation, for batches in a loop; unspecified contents after an error).
    #[pyo3(
        signature = (q, *, coordinates=Wrap(Coordinates::KappaPhi), out=None),
        text_signature = "($self, q, *, coordinates=\"kappa_phi\", out=None)"
    )]
    fn forward<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        coordinates: Wrap<Coordinates>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (r, c) = (&self.inner, coordinates.0);
        self.map_q_batched(
            q,
            &[r.n_segments() + 1, 4, 4],
            out,
            |x, o| r.forward_into(x, c, o),
            |x, o| crate::batch::forward(r, x, c, o),
        )
    }

    /// Backbone points (m·points_per_segment + 1, 3) in m: the base, then evenly spaced
    /// points of each segment ending at its tip.
    #[pyo3(
        signature = (q, points_per_segment=None, *, coordinates=Wrap(Coordinates::KappaPhi)),
        text_signature = "($self, q, points_per_segment=None, *, coordinates=\"kappa_phi\")"
    )]
    fn backbone<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        points_per_segment: Option<&Bound<'py, PyAny>>,
        coordinates: Wrap<Coordinates>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (r, c) = (&self.inner, coordinates.0);
        let pps = opt_int_arg("points_per_segment", points_per_segment, 1)?.unwrap_or(20);
        let k = r
            .n_segments()
            .checked_mul(pps)
            .and_then(|v| v.checked_add(1))
            .ok_or_else(|| value_error("points_per_segment", "points_per_segment: too large"))?;
        self.map_q(q, &[k, 3], None, |x, o| r.backbone_into(x, c, pps, o))
    }

    /// Private: whole-backbone clearance from obstacle tuples (see `tdcr.Robot.clearance`).
    #[pyo3(
        signature = (q, obstacles, *, coordinates=Wrap(Coordinates::KappaPhi)),
        text_signature = "($self, q, obstacles, *, coordinates=\"kappa_phi\")"
    )]
    fn _clearance<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        obstacles: &Bound<'py, pyo3::types::PyList>,
        coordinates: Wrap<Coordinates>,
    ) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        super::clearance::backbone_clearance(q.py(), &self.inner, q, obstacles, coordinates.0)
    }

    /// The (4, 4) frame at arc length `s` (m) from the base, 0 ≤ s ≤ total_length.
    #[pyo3(
        signature = (q, s, *, coordinates=Wrap(Coordinates::KappaPhi)),
        text_signature = "($self, q, s, *, coordinates=\"kappa_phi\")"
    )]
    fn frame_at<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        s: &Bound<'py, PyAny>,
        coordinates: Wrap<Coordinates>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (r, c) = (&self.inner, coordinates.0);
        let p = Point::ArcLength(real("s", s)?);
        self.map_q(q, &[4, 4], None, |x, o| {
            r.frame_at(x, c, p).map(|t| t.write_matrix(o))
        })
    }

    /// Frames of the discrete disk chain (1 + Σ n_i, 4, 4): the base disk, then every disk.
    /// Between two disks: a straight half-link ds/2, a bend δ = κ·ds, a half-link ds/2
    /// (ERRATA E7; the MuJoCo model). Uses each segment's `disks` unless
    /// `disks_per_segment` is given. Torsion-free robots only.
    #[pyo3(
        signature = (q, disks_per_segment=None, *, coordinates=Wrap(Coordinates::KappaPhi)),
        text_signature = "($self, q, disks_per_segment=None, *, coordinates=\"kappa_phi\")"
    )]
    fn disk_frames<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        disks_per_segment: Option<&Bound<'py, PyAny>>,
        coordinates: Wrap<Coordinates>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (r, c) = (&self.inner, coordinates.0);
        let dps = opt_int_arg("disks_per_segment", disks_per_segment, 1)?;
        let counts = r.disk_counts(dps).map_err(core_err)?;
        let total = counts
            .iter()
            .try_fold(1usize, |a, &c| a.checked_add(c))
            .ok_or_else(|| value_error("disks_per_segment", "disks_per_segment: too many disks"))?;
        self.map_q(q, &[total, 4, 4], None, |x, o| {
            for (f, o) in r.disk_frames(x, c, dps)?.iter().zip(o.chunks_exact_mut(16)) {
                f.write_matrix(o);
            }
            Ok(())
        })
    }

    /// The (6, 2m) Jacobian of frame `point` (default: the tip) or of the frame at arc
    /// length `s` (m); rows [v; ω], columns per q entry.
    ///
    /// kind: "hybrid" (default): [ṗ; ω] both in base-frame components (m/s, rad/s);
    /// "spatial": (Ṫ T⁻¹)∨, the paper's eq (37) with (49), (54) corrected (ERRATA E9, E14);
    /// "body": (T⁻¹ Ṫ)∨ in the moving frame. Analytic and exact at κ = 0.
    ///
    /// out: optional writeable C-contiguous float64 array of the result's shape, written and
    /// returned (as for `forward`).
    #[pyo3(
        signature = (q, point=None, *, s=None, kind=Wrap(JacobianKind::Hybrid), coordinates=Wrap(Coordinates::KappaPhi), out=None),
        text_signature = "($self, q, point=None, *, s=None, kind=\"hybrid\", coordinates=\"kappa_phi\", out=None)"
    )]
    fn jacobian<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
        s: Option<&Bound<'py, PyAny>>,
        kind: Wrap<JacobianKind>,
        coordinates: Wrap<Coordinates>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (r, c, k) = (&self.inner, coordinates.0, kind.0);
        let p = point_of(r, point, s)?;
        self.map_q_batched(
            q,
            &[6, r.n_config()],
            out,
            |x, o| r.jacobian_into(x, c, p, k, o),
            |x, o| crate::batch::jacobian(r, x, c, p, k, o),
        )
    }

    /// Tendon lengths (n_tendons,) in m, eq (19) (arcs) or the disk chord law (E7).
    ///
    /// reference: "base" (default): from the base disk to its termination disk through every
    /// proximal segment, as a motor or a MuJoCo tendon sees it; "segment": each tendon's
    /// length inside its own segment (the paper's q_{i−1}).
    #[pyo3(
        signature = (q, reference=Wrap(Reference::Base), *, coordinates=Wrap(Coordinates::KappaPhi)),
        text_signature = "($self, q, reference=\"base\", *, coordinates=\"kappa_phi\")"
    )]
    fn tendon_lengths<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        reference: Wrap<Reference>,
        coordinates: Wrap<Coordinates>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (r, c, rf) = (&self.inner, coordinates.0, reference.0);
        self.map_q(q, &[r.n_tendons()], None, |x, o| {
            r.tendon_lengths_into(x, c, rf, o)
        })
    }

    /// ∂(tendon lengths)/∂q, (n_tendons, 2m) in m per unit of q (ERRATA E19); `reference` as
    /// for `tendon_lengths`.
    #[pyo3(
        signature = (q, reference=Wrap(Reference::Base), *, coordinates=Wrap(Coordinates::KappaPhi)),
        text_signature = "($self, q, reference=\"base\", *, coordinates=\"kappa_phi\")"
    )]
    fn tendon_length_jacobian<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        reference: Wrap<Reference>,
        coordinates: Wrap<Coordinates>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (r, c, rf) = (&self.inner, coordinates.0, reference.0);
        self.map_q(q, &[r.n_tendons(), r.n_config()], None, |x, o| {
            r.tendon_length_jacobian_into(x, c, rf, o)
        })
    }

    /// The configuration (2m,) that produces tendon `lengths` (m): eq (26) with atan2 and
    /// eq (31), generalised to n tendons by a least-squares fit; exact at κ = 0 (φ = 0 there).
    /// `reference` as for `tendon_lengths` (default "base").
    ///
    /// Raises InfeasibleError (a ValueError) when no configuration of the inextensible robot
    /// produces the lengths: the fitted backbone length differs from ℓ by more than
    /// tolerance·ℓ, a tendon is off the fit by more than tolerance·ℓ, or κ·R ≥ 1; TdcrError (a
    /// ValueError) when they are non-positive or not finite. The message adds a hint when
    /// another reading fits: the other `reference`, displacements instead of lengths
    /// (`Robot.configuration_from_displacements`), or disk-chord lengths on a continuous-arc
    /// segment (`Segment(disks=n)` or a looser `tolerance`).
    #[pyo3(
        signature = (lengths, reference=Wrap(Reference::Base), *, coordinates=Wrap(Coordinates::KappaPhi), tolerance=Tolerance(crate::DEFAULT_TOLERANCE)),
        text_signature = "($self, lengths, reference=\"base\", *, coordinates=\"kappa_phi\", tolerance=1e-06)"
    )]
    fn configuration<'py>(
        &self,
        lengths: &Bound<'py, PyAny>,
        reference: Wrap<Reference>,
        coordinates: Wrap<Coordinates>,
        tolerance: Tolerance,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (r, c, rf) = (&self.inner, coordinates.0, reference.0);
        let tol = tolerance.0;
        self.map_lengths(lengths, &[r.n_config()], |x, o| {
            r.configuration_into(x, rf, c, tol, o)
        })
    }

    /// ∂q/∂(tendon lengths), (2m, n_tendons): eq (50)–(51) corrected per ERRATA E13 and
    /// generalised (the exact gradient of `configuration`). In kappa_phi coordinates it is
    /// unbounded at κ = 0 (ValueError); use coordinates="curvature" there.
    #[pyo3(
        signature = (lengths, reference=Wrap(Reference::Base), *, coordinates=Wrap(Coordinates::KappaPhi), tolerance=Tolerance(crate::DEFAULT_TOLERANCE)),
        text_signature = "($self, lengths, reference=\"base\", *, coordinates=\"kappa_phi\", tolerance=1e-06)"
    )]
    fn actuation_jacobian<'py>(
        &self,
        lengths: &Bound<'py, PyAny>,
        reference: Wrap<Reference>,
        coordinates: Wrap<Coordinates>,
        tolerance: Tolerance,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (r, c, rf) = (&self.inner, coordinates.0, reference.0);
        let tol = tolerance.0;
        self.map_lengths(lengths, &[r.n_config(), r.n_tendons()], |x, o| {
            r.actuation_jacobian_into(x, rf, c, tol, o)
        })
    }

    /// The complete Jacobian (6, n_tendons) from tendon velocities (m/s) to the twist of a
    /// point, eq (53), (55) corrected per ERRATA E14: jacobian(q) @ actuation_jacobian.
    #[pyo3(
        signature = (lengths, point=None, *, s=None, kind=Wrap(JacobianKind::Hybrid), reference=Wrap(Reference::Base), tolerance=Tolerance(crate::DEFAULT_TOLERANCE)),
        text_signature = "($self, lengths, point=None, *, s=None, kind=\"hybrid\", reference=\"base\", tolerance=1e-06)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn tendon_jacobian<'py>(
        &self,
        lengths: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
        s: Option<&Bound<'py, PyAny>>,
        kind: Wrap<JacobianKind>,
        reference: Wrap<Reference>,
        tolerance: Tolerance,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (r, k, rf) = (&self.inner, kind.0, reference.0);
        let p = point_of(r, point, s)?;
        let tol = tolerance.0;
        self.map_lengths(lengths, &[6, r.n_tendons()], |x, o| {
            r.tendon_jacobian_into(x, p, k, rf, tol, o)
        })
    }
}

/// Converts q from [κ1, φ1, …] to the curvature vector [κx1, κy1, …] (1/m); shape (2m,) or
/// (N, 2m).
#[pyfunction]
pub fn to_curvature<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    convert_pairs(py, q, |k, phi| (k * phi.cos(), k * phi.sin()))
}

/// Converts the curvature vector [κx1, κy1, …] to [κ1, φ1, …] with κ ≥ 0, φ = atan2(κy, κx)
/// and φ = 0 at κ = 0 (ERRATA E4).
#[pyfunction]
pub fn to_kappa_phi<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    convert_pairs(py, q, crate::model::kappa_phi_of)
}

/// q = [κ1, φ1, …] (kappa_phi) in `convention` → torsion-free [κ1, ψ1, …]
/// (`Convention::to_torsion_free`).
#[pyfunction]
pub fn _to_torsion_free(mut q: Vec<f64>, convention: &str) -> PyResult<Vec<f64>> {
    even_length(&q)?;
    guarded(|| Convention::parse(convention))?.to_torsion_free(&mut q);
    Ok(q)
}

/// Torsion-free [κ1, ψ1, …] → q = [κ1, φ1, …] in `convention`, angles wrapped to (−π, π]
/// (`Convention::from_torsion_free`).
#[pyfunction]
pub fn _from_torsion_free(mut q: Vec<f64>, convention: &str) -> PyResult<Vec<f64>> {
    even_length(&q)?;
    guarded(|| Convention::parse(convention))?.from_torsion_free(&mut q);
    Ok(q)
}

fn even_length(q: &[f64]) -> PyResult<()> {
    if q.len() % 2 == 0 {
        Ok(())
    } else {
        Err(shape_error("q", "(2m,)", &[q.len()]))
    }
}

fn convert_pairs<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    f: impl Fn(f64, f64) -> (f64, f64),
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let x = input("q", q)?;
    let last = x.shape.last().copied().unwrap_or(0);
    if x.shape.is_empty() || x.shape.len() > 2 || last % 2 != 0 || last == 0 {
        return Err(shape_error(
            "q",
            "(2m,) or (N, 2m) with pairs per segment",
            &x.shape,
        ));
    }
    guarded(|| crate::error::check_finite("q", &x.data))?;
    let out = PyArrayDyn::<f64>::zeros(py, x.shape.as_slice(), false);
    // SAFETY: `out` is new and not shared with Python yet.
    let slice = unsafe { out.as_slice_mut() }.expect("new array is contiguous");
    for (o, i) in slice.chunks_exact_mut(2).zip(x.data.chunks_exact(2)) {
        let (a, b) = f(i[0], i[1]);
        if !(a.is_finite() && b.is_finite()) {
            return Err(value_error(
                "q",
                format!(
                "q: the pair ({}, {}) converts to a non-finite value (it overflows the float range)",
                i[0], i[1]
            )));
        }
        o[0] = a;
        o[1] = b;
    }
    Ok(out)
}
