//! `Segment` and `Robot` classes.

use super::convert::{core_err, guarded, input, int_arg, map_items, map_items_into, opt_int_arg};
use crate::{Convention, Coordinates, JacobianKind, Point, Reference, Robot, Segment};
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};

/// One constant-curvature segment of a tendon-driven continuum robot (SI units).
///
/// Args:
///     length: backbone arc length ℓ in m (inextensible), > 0.
///     tendon_radius: radius R of the tendon holes in m, > 0.
///     tendon_angles: hole angles β_j in rad, from the x axis about z, n ≥ 3 distinct
///         values. Default: the paper's eq (18) placement 3π/2, 5π/6, π/6.
///     disks: number of spacer disks (gaps of ℓ/n). When set, tendon lengths follow the
///         straight-chord law between disks (ERRATA E7) instead of continuous arcs.
///     radius: outer radius in m, used for collision checks by the planner.
///     max_curvature: the largest |κ| in 1/m the planner may command.
///     stroke: (lo, hi) in m, lo ≤ 0 ≤ hi: the allowed change of each of this segment's
///         tendons' base-referenced length from its straight-robot value; the planner
///         saturates the curvature to respect it.
#[pyclass(frozen, module = "tdcr._core", name = "Segment", eq)]
#[derive(Clone, PartialEq)]
pub struct PySegment {
    pub inner: Segment,
}

#[pymethods]
impl PySegment {
    #[new]
    #[pyo3(signature = (length, tendon_radius, tendon_angles=None, disks=None, radius=None, max_curvature=None, stroke=None))]
    fn new(
        length: f64,
        tendon_radius: f64,
        tendon_angles: Option<&Bound<'_, PyAny>>,
        disks: Option<&Bound<'_, PyAny>>,
        radius: Option<f64>,
        max_curvature: Option<f64>,
        stroke: Option<(f64, f64)>,
    ) -> PyResult<Self> {
        let disks = opt_int_arg("disks", disks, 1)?;
        let angles = match tendon_angles {
            None => None,
            Some(a) => {
                let x = input("tendon_angles", a)?;
                if x.shape.len() != 1 {
                    return Err(PyValueError::new_err(format!(
                        "tendon_angles: expected shape (n,) with n >= 3, got {} dimensions",
                        x.shape.len()
                    )));
                }
                Some(x.data.into_owned())
            }
        };
        let mut inner = Segment::new(length, tendon_radius, angles, disks, radius, max_curvature)
            .map_err(core_err)?;
        if let Some((lo, hi)) = stroke {
            inner = inner.with_stroke(lo, hi).map_err(core_err)?;
        }
        Ok(Self { inner })
    }

    /// Backbone arc length ℓ (m).
    #[getter]
    fn length(&self) -> f64 {
        self.inner.length
    }
    /// Tendon hole radius R (m).
    #[getter]
    fn tendon_radius(&self) -> f64 {
        self.inner.tendon_radius
    }
    /// Tendon hole angles β_j (rad), as a tuple.
    #[getter]
    fn tendon_angles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.inner.tendon_angles)
    }
    /// Number of spacer disks, or None for the continuous-arc tendon law.
    #[getter]
    fn disks(&self) -> Option<usize> {
        self.inner.disks
    }
    /// Outer radius (m) for collision checks, or None.
    #[getter]
    fn radius(&self) -> Option<f64> {
        self.inner.radius
    }
    /// Largest |κ| (1/m) the planner may command, or None.
    #[getter]
    fn max_curvature(&self) -> Option<f64> {
        self.inner.max_curvature
    }
    /// Stroke range (lo, hi) in m of this segment's tendons, or None (see class doc).
    #[getter]
    fn stroke(&self) -> Option<(f64, f64)> {
        self.inner.stroke
    }
    /// Number of tendons that end in this segment.
    #[getter]
    fn n_tendons(&self) -> usize {
        self.inner.n_tendons()
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Segment(length={}, tendon_radius={}, tendon_angles={:?}, disks={}, radius={}, max_curvature={}, stroke={})",
            s.length,
            s.tendon_radius,
            s.tendon_angles,
            opt(s.disks),
            opt(s.radius),
            opt(s.max_curvature),
            s.stroke.map_or_else(|| "None".to_string(), |(a, b)| format!("({a}, {b})"))
        )
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let s = &slf.get().inner;
        let args = (
            s.length,
            s.tendon_radius,
            PyTuple::new(py, &s.tendon_angles)?,
            s.disks,
            s.radius,
            s.max_curvature,
            s.stroke,
        )
            .into_pyobject(py)?;
        Ok((slf.get_type(), args))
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

fn coords(s: &str) -> PyResult<Coordinates> {
    Coordinates::parse(s).map_err(core_err)
}

fn point_of(point: Option<usize>, s: Option<f64>, m: usize) -> PyResult<Point> {
    match (point, s) {
        (Some(_), Some(_)) => Err(PyValueError::new_err(
            "point, s: give a frame index or an arc length, not both",
        )),
        (Some(k), None) => Ok(Point::Frame(k)),
        (None, Some(s)) => Ok(Point::ArcLength(s)),
        (None, None) => Ok(Point::Frame(m)),
    }
}

#[pymethods]
impl PyRobot {
    #[new]
    #[pyo3(signature = (segments, convention="torsion_free"))]
    fn new(segments: &Bound<'_, PyAny>, convention: &str) -> PyResult<Self> {
        let conv = Convention::parse(convention).map_err(core_err)?;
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
        Robot::new(segs, conv)
            .map(|inner| Self { inner })
            .map_err(core_err)
    }

    /// A robot of `n_segments` identical segments (keyword arguments as for Segment).
    #[classmethod]
    #[pyo3(signature = (n_segments, length, tendon_radius, *, convention="torsion_free", tendon_angles=None, disks=None, radius=None, max_curvature=None, stroke=None))]
    #[allow(clippy::too_many_arguments)]
    fn uniform<'py>(
        cls: &Bound<'py, PyType>,
        n_segments: &Bound<'py, PyAny>,
        length: f64,
        tendon_radius: f64,
        convention: &str,
        tendon_angles: Option<&Bound<'py, PyAny>>,
        disks: Option<&Bound<'py, PyAny>>,
        radius: Option<f64>,
        max_curvature: Option<f64>,
        stroke: Option<(f64, f64)>,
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
        )?;
        let py = cls.py();
        let segs = (0..n_segments)
            .map(|_| Py::new(py, seg.clone()))
            .collect::<PyResult<Vec<_>>>()?;
        cls.call1((segs, convention))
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
    #[pyo3(signature = (q, *, coordinates="kappa_phi", out=None))]
    fn forward<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        coordinates: &str,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c = coords(coordinates)?;
        let m = self.inner.n_segments();
        map_items_into(
            py,
            "q",
            "2m configuration values",
            q,
            2 * m,
            &[m + 1, 4, 4],
            out,
            |x, out| self.inner.forward_into(x, c, out),
        )
    }

    /// Backbone points (m·points_per_segment + 1, 3) in m: the base, then evenly spaced
    /// points of each segment ending at its tip.
    #[pyo3(signature = (q, points_per_segment=None, *, coordinates="kappa_phi"))]
    fn backbone<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        points_per_segment: Option<&Bound<'py, PyAny>>,
        coordinates: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c = coords(coordinates)?;
        let points_per_segment =
            opt_int_arg("points_per_segment", points_per_segment, 1)?.unwrap_or(20);
        let m = self.inner.n_segments();
        let k = m
            .checked_mul(points_per_segment)
            .and_then(|v| v.checked_add(1))
            .ok_or_else(|| PyValueError::new_err("points_per_segment: too large"))?;
        map_items(
            py,
            "q",
            "2m configuration values",
            q,
            2 * m,
            &[k, 3],
            |x, out| self.inner.backbone_into(x, c, points_per_segment, out),
        )
    }

    /// The (4, 4) frame at arc length `s` (m) from the base, 0 ≤ s ≤ total_length.
    #[pyo3(signature = (q, s, *, coordinates="kappa_phi"))]
    fn frame_at<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        s: f64,
        coordinates: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c = coords(coordinates)?;
        let m = self.inner.n_segments();
        map_items(
            py,
            "q",
            "2m configuration values",
            q,
            2 * m,
            &[4, 4],
            |x, out| {
                self.inner
                    .frame_at(x, c, Point::ArcLength(s))
                    .map(|t| t.write_matrix(out))
            },
        )
    }

    /// Frames of the discrete disk chain (1 + Σ n_i, 4, 4): the base disk, then every disk.
    /// Between two disks: a straight half-link ds/2, a bend δ = κ·ds, a half-link ds/2
    /// (ERRATA E7; the MuJoCo model). Uses each segment's `disks` unless
    /// `disks_per_segment` is given. Torsion-free robots only.
    #[pyo3(signature = (q, disks_per_segment=None, *, coordinates="kappa_phi"))]
    fn disk_frames<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        disks_per_segment: Option<&Bound<'py, PyAny>>,
        coordinates: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c = coords(coordinates)?;
        let disks_per_segment = opt_int_arg("disks_per_segment", disks_per_segment, 1)?;
        let counts = self
            .inner
            .disk_counts(disks_per_segment)
            .map_err(core_err)?;
        let total = counts
            .iter()
            .try_fold(1usize, |a, &c| a.checked_add(c))
            .ok_or_else(|| PyValueError::new_err("disks_per_segment: too many disks"))?;
        let m = self.inner.n_segments();
        map_items(
            py,
            "q",
            "2m configuration values",
            q,
            2 * m,
            &[total, 4, 4],
            |x, out| {
                let frames = self.inner.disk_frames(x, c, disks_per_segment)?;
                for (i, f) in frames.iter().enumerate() {
                    f.write_matrix(&mut out[16 * i..16 * i + 16]);
                }
                Ok(())
            },
        )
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
    #[pyo3(signature = (q, point=None, *, s=None, kind="hybrid", coordinates="kappa_phi", out=None))]
    #[allow(clippy::too_many_arguments)]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
        s: Option<f64>,
        kind: &str,
        coordinates: &str,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c = coords(coordinates)?;
        let kind = JacobianKind::parse(kind).map_err(core_err)?;
        let m = self.inner.n_segments();
        let p = point_of(opt_int_arg("point", point, 0)?, s, m)?;
        self.inner.locate(p).map_err(core_err)?;
        map_items_into(
            py,
            "q",
            "2m configuration values",
            q,
            2 * m,
            &[6, 2 * m],
            out,
            |x, out| self.inner.jacobian_into(x, c, p, kind, out),
        )
    }

    /// Tendon lengths (n_tendons,) in m, eq (19) (arcs) or the disk chord law (E7).
    ///
    /// reference: "segment": each tendon's length inside its own segment (the paper's
    /// q_{i−1}); "base": from the base disk to its termination disk through every proximal
    /// segment, as a motor or a MuJoCo tendon sees it.
    #[pyo3(signature = (q, reference="segment", *, coordinates="kappa_phi"))]
    fn tendon_lengths<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        reference: &str,
        coordinates: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c = coords(coordinates)?;
        let r = Reference::parse(reference).map_err(core_err)?;
        let m = self.inner.n_segments();
        let n = self.inner.n_tendons();
        map_items(
            py,
            "q",
            "2m configuration values",
            q,
            2 * m,
            &[n],
            |x, out| self.inner.tendon_lengths_into(x, c, r, out),
        )
    }

    /// ∂(tendon lengths)/∂q, (n_tendons, 2m) in m per unit of q (ERRATA E19).
    #[pyo3(signature = (q, reference="segment", *, coordinates="kappa_phi"))]
    fn tendon_length_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        reference: &str,
        coordinates: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c = coords(coordinates)?;
        let r = Reference::parse(reference).map_err(core_err)?;
        let m = self.inner.n_segments();
        let n = self.inner.n_tendons();
        map_items(
            py,
            "q",
            "2m configuration values",
            q,
            2 * m,
            &[n, 2 * m],
            |x, out| self.inner.tendon_length_jacobian_into(x, c, r, out),
        )
    }

    /// The configuration (2m,) that produces tendon `lengths` (m): eq (26) with atan2 and
    /// eq (31), generalised to n tendons by a least-squares fit; exact at κ = 0 (φ = 0 there).
    ///
    /// Raises ValueError when the lengths are non-positive or not finite, or when no
    /// configuration of the inextensible robot produces them: the fitted backbone length
    /// differs from ℓ by more than tolerance·ℓ, a tendon is off the fit by more than
    /// tolerance·ℓ, or κ·R ≥ 1.
    #[pyo3(signature = (lengths, reference="segment", *, coordinates="kappa_phi", tolerance=crate::DEFAULT_TOLERANCE))]
    fn configuration<'py>(
        &self,
        py: Python<'py>,
        lengths: &Bound<'py, PyAny>,
        reference: &str,
        coordinates: &str,
        tolerance: f64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c = coords(coordinates)?;
        let r = Reference::parse(reference).map_err(core_err)?;
        let m = self.inner.n_segments();
        let n = self.inner.n_tendons();
        map_items(
            py,
            "lengths",
            "one length per tendon",
            lengths,
            n,
            &[2 * m],
            |x, out| self.inner.configuration_into(x, r, c, tolerance, out),
        )
    }

    /// ∂q/∂(tendon lengths), (2m, n_tendons): eq (50)–(51) corrected per ERRATA E13 and
    /// generalised (the exact gradient of `configuration`). In kappa_phi coordinates it is
    /// unbounded at κ = 0 (ValueError); use coordinates="curvature" there.
    #[pyo3(signature = (lengths, reference="segment", *, coordinates="kappa_phi", tolerance=crate::DEFAULT_TOLERANCE))]
    fn actuation_jacobian<'py>(
        &self,
        py: Python<'py>,
        lengths: &Bound<'py, PyAny>,
        reference: &str,
        coordinates: &str,
        tolerance: f64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c = coords(coordinates)?;
        let r = Reference::parse(reference).map_err(core_err)?;
        let m = self.inner.n_segments();
        let n = self.inner.n_tendons();
        map_items(
            py,
            "lengths",
            "one length per tendon",
            lengths,
            n,
            &[2 * m, n],
            |x, out| self.inner.actuation_jacobian_into(x, r, c, tolerance, out),
        )
    }

    /// The complete Jacobian (6, n_tendons) from tendon velocities (m/s) to the twist of a
    /// point, eq (53), (55) corrected per ERRATA E14: jacobian(q) @ actuation_jacobian.
    #[pyo3(signature = (lengths, point=None, *, s=None, kind="hybrid", reference="segment", tolerance=crate::DEFAULT_TOLERANCE))]
    #[allow(clippy::too_many_arguments)]
    fn tendon_jacobian<'py>(
        &self,
        py: Python<'py>,
        lengths: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
        s: Option<f64>,
        kind: &str,
        reference: &str,
        tolerance: f64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let kind = JacobianKind::parse(kind).map_err(core_err)?;
        let r = Reference::parse(reference).map_err(core_err)?;
        let m = self.inner.n_segments();
        let n = self.inner.n_tendons();
        let p = point_of(opt_int_arg("point", point, 0)?, s, m)?;
        self.inner.locate(p).map_err(core_err)?;
        map_items(
            py,
            "lengths",
            "one length per tendon",
            lengths,
            n,
            &[6, n],
            |x, out| {
                self.inner
                    .tendon_jacobian_into(x, p, kind, r, tolerance, out)
            },
        )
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
    convert_pairs(py, q, |x, y| {
        let k = x.hypot(y);
        (
            k,
            if k > 0.0 {
                crate::model::phi_of(x, y)
            } else {
                0.0
            },
        )
    })
}

fn convert_pairs<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    f: impl Fn(f64, f64) -> (f64, f64),
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let x = input("q", q)?;
    let last = x.shape.last().copied().unwrap_or(0);
    if x.shape.is_empty() || x.shape.len() > 2 || last % 2 != 0 || last == 0 {
        return Err(PyValueError::new_err(format!(
            "q: expected shape (2m,) or (N, 2m) with pairs per segment, got {:?}",
            x.shape
        )));
    }
    guarded(|| crate::error::check_finite("q", &x.data))?;
    let out = PyArrayDyn::<f64>::zeros(py, x.shape.as_slice(), false);
    // SAFETY: `out` is new and not shared with Python yet.
    let slice = unsafe { out.as_slice_mut() }.expect("new array is contiguous");
    for (o, i) in slice.chunks_exact_mut(2).zip(x.data.chunks_exact(2)) {
        let (a, b) = f(i[0], i[1]);
        if !(a.is_finite() && b.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "q: the pair ({}, {}) converts to a non-finite value (it overflows the float range)",
                i[0], i[1]
            )));
        }
        o[0] = a;
        o[1] = b;
    }
    Ok(out)
}

/// Benchmark support, not API: runs `op` ("forward", "jacobian", "jacobian_spatial",
/// "tendon_lengths" (base reference) or "dcm" (tip_velocity [0.01, 0, 0] m/s)) `n` times in
/// the core at q, into one kept buffer, holding the GIL; returns a checksum. With it
/// benchmarks/run.py times the native call in the same interleaved run as the Python call,
/// so the binding overhead (their difference) sees the same machine noise.
#[pyfunction]
pub fn _native_loop(
    robot: &Bound<'_, PyRobot>,
    op: &str,
    q: &Bound<'_, PyAny>,
    n: &Bound<'_, PyAny>,
) -> PyResult<f64> {
    let r: &Robot = &robot.get().inner;
    let n = int_arg("n", n, 0)?;
    let x = input("q", q)?;
    let q: &[f64] = &x.data;
    r.check_q(q).map_err(core_err)?;
    let m = r.n_segments();
    let mut out = vec![0.0; (16 * (m + 1)).max(12 * m).max(r.n_tendons())];
    let kc = Coordinates::KappaPhi;
    let tip = Point::Frame(m);
    const OPS: [&str; 5] = [
        "forward",
        "jacobian",
        "jacobian_spatial",
        "tendon_lengths",
        "dcm",
    ];
    let which = OPS.iter().position(|&o| o == op).ok_or_else(|| {
        core_err(crate::Error::Choice {
            arg: "op",
            got: op.into(),
            expected: "'forward', 'jacobian', 'jacobian_spatial', 'tendon_lengths', 'dcm'",
        })
    })?;
    // one monomorphic loop per op, so that the dispatch is not timed
    fn run(
        n: usize,
        out: &mut [f64],
        mut f: impl FnMut(&mut [f64]) -> crate::Result<()>,
    ) -> crate::Result<f64> {
        let mut sum = 0.0;
        for _ in 0..n {
            f(out)?;
            sum += std::hint::black_box(out[1]);
        }
        Ok(sum)
    }
    let nt = r.n_tendons();
    guarded(|| match which {
        0 => run(n, &mut out[..16 * (m + 1)], |o| {
            r.forward_into(std::hint::black_box(q), kc, o)
        }),
        1 => run(n, &mut out[..12 * m], |o| {
            r.jacobian_into(std::hint::black_box(q), kc, tip, JacobianKind::Hybrid, o)
        }),
        2 => run(n, &mut out[..12 * m], |o| {
            r.jacobian_into(std::hint::black_box(q), kc, tip, JacobianKind::Spatial, o)
        }),
        3 => run(n, &mut out[..nt], |o| {
            r.tendon_lengths_into(std::hint::black_box(q), kc, Reference::Base, o)
        }),
        _ => run(n, &mut out[..2 * m], |o| {
            let tip = crate::dcm::DcmRequest::tip(&[0.01, 0.0, 0.0], crate::dcm::Task::Position);
            crate::dcm::dcm_step(r, std::hint::black_box(q), kc, &tip, o)
        }),
    })
}
