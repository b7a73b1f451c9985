"""Property-based fuzzing of every public entry point of tdcr (hypothesis).

Every call either returns finite float64 results of the documented shape that are identical
(bit for bit) to the call with a float64 C-contiguous array, or raises ValueError/TypeError
whose message names the argument at fault. Never a panic (pyo3 ``PanicException``), an
``internal error`` RuntimeError, any other exception type, a crash, a silent NaN/inf, or a
mutated input. Inputs: wrong shapes (0-d, empty, ragged, extra axes), dtypes (int, float32,
float16, complex, bool, str, bytes, datetime, object, structured), Fortran-ordered,
non-contiguous, reversed, read-only and big-endian arrays, lists and tuples; NaN, ±inf,
subnormal, tiny and huge magnitudes.

The few failures that are documented known bugs (``_fuzz_util.known_*``, listed in
docs/reliability.md) are counted instead of failing; each also has a strict-xfail reproducer
in tests/contract/test_regressions.py.

Runs deterministically (``derandomize``) in about 30 s. ``TDCR_FUZZ_SCALE=10`` multiplies every
example budget; ``TDCR_FUZZ_RANDOM=1`` draws fresh random examples instead. The number of
generated cases and API calls is printed at the end of the module (``-rA`` or the terminal
summary line "test_fuzz: …").
"""

from __future__ import annotations

import math
import os
import pickle
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import tdcr

from _fuzz_util import (
    CALLS,
    CASES,
    KNOWN_HITS,
    all_finite,
    assert_names,
    attempt,
    finite_or_known,
    hit,
    known_conversion_overflow,
    known_nan_region,
    layouts,
    message,
    names,
    pieces_at,
    snapshot,
    unchanged,
)

SCALE = float(os.environ.get("TDCR_FUZZ_SCALE", "1"))
COMPLEX_WARNING = getattr(np, "exceptions", np).ComplexWarning  # numpy < 1.25: np.ComplexWarning
RANDOM = bool(os.environ.get("TDCR_FUZZ_RANDOM"))


def fuzz(n: int):
    return settings(
        max_examples=max(1, int(n * SCALE)),
        deadline=None,
        derandomize=not RANDOM,
        database=None,
        print_blob=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
    )


@pytest.fixture(scope="module", autouse=True)
def _report_counts(request):
    yield
    total = sum(CASES.values())
    calls = sum(CALLS.values())
    line = f"test_fuzz: {total} generated cases, {calls} API calls; known-bug hits {dict(sorted(KNOWN_HITS.items()))}"
    capture = request.config.pluginmanager.get_plugin("capturemanager")
    tr = request.config.pluginmanager.get_plugin("terminalreporter")
    if capture is not None and tr is not None:
        with capture.global_and_fixture_disabled():
            tr.write_line("")
            tr.write_line(line)
    else:
        print(line)
    out = os.environ.get("TDCR_FUZZ_COUNTS")
    if out:
        with open(out, "w") as fh:
            fh.write(line + "\n" + "\n".join(f"{k}: {v}" for k, v in sorted(CASES.items())) + "\n")


def case(name: str) -> None:
    CASES[name] += 1


# ---------------------------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------------------------
MAXF = sys.float_info.max
SPECIAL = [
    0.0,
    -0.0,
    5e-324,
    -5e-324,
    1e-310,
    2.2250738585072014e-308,
    1e-300,
    -1e-300,
    1e-150,
    1e-12,
    -1e-8,
    1e-3,
    0.2,
    1.0,
    math.pi,
    -math.pi,
    2 * math.pi,
    7.0,
    10.0,
    1e3,
    1e8,
    1e150,
    1e300,
    -1e300,
    MAXF,
    -MAXF,
]
moderate = st.floats(-30.0, 30.0, allow_nan=False)
wild = st.floats(allow_nan=False, allow_infinity=False)
values = st.one_of(moderate, moderate, st.sampled_from(SPECIAL), wild)
NONFINITE = [math.nan, math.inf, -math.inf]
COORDS = st.sampled_from(["kappa_phi", "curvature"])
KINDS = st.sampled_from(["hybrid", "spatial", "body"])
REFS = st.sampled_from(["segment", "base"])
LENGTH_CHOICES = [1e-6, 1e-3, 0.2, 1.0, 10.0]


@st.composite
def segments(draw, disks=None):
    length = draw(st.one_of(st.sampled_from(LENGTH_CHOICES), st.floats(1e-6, 10.0)))
    radius = length * draw(st.sampled_from([1e-3, 0.05, 0.1, 0.3]))
    angles = None
    if draw(st.booleans()):
        n = draw(st.integers(3, 6))
        base = 2 * math.pi * np.arange(n) / n
        jitter = draw(hnp.arrays(np.float64, n, elements=st.floats(-0.3, 0.3)))
        angles = (base + jitter).tolist()
    if disks is None:
        disks = draw(st.one_of(st.none(), st.integers(1, 12)))
    return tdcr.Segment(length, radius, tendon_angles=angles, disks=disks)


@st.composite
def robots(draw, max_segments=3, disks=None, convention=None):
    m = draw(st.integers(1, max_segments))
    segs = [draw(segments(disks=disks)) for _ in range(m)]
    conv = convention or draw(st.sampled_from(["torsion_free", "paper"]))
    return tdcr.Robot(segs, convention=conv)


def curvature_limits(robot) -> np.ndarray:
    """κR < 1 of every tendon routed through each segment (ERRATA S4, S10) and, with disks,
    a bend δ = κ·ℓ/n < π between two disks (S5)."""
    segs = robot.segments
    lim = np.array([1.0 / max(s.tendon_radius for s in segs[i:]) for i in range(len(segs))])
    for i, s in enumerate(segs):
        if s.disks:
            lim[i] = min(lim[i], math.pi * s.disks / s.length)
    return lim


@st.composite
def physical_q(draw, robot, coordinates="kappa_phi", batch=None):
    """Configurations inside the physical range (|κ|R < 0.95), with special bends."""
    lim = curvature_limits(robot)
    lengths = np.array([s.length for s in robot.segments])
    frac = st.one_of(st.floats(-0.95, 0.95), st.sampled_from([0.0, 1e-300, -1e-300, 1e-12, 0.5, -0.9]))
    thetas = st.sampled_from([math.pi, 2 * math.pi, 3 * math.pi, -2 * math.pi])
    n = 1 if batch is None else batch
    rows = []
    for _ in range(n):
        row = []
        for i in range(robot.n_segments):
            if draw(st.integers(0, 5)) == 0:  # exact bend angles π, 2π, 3π where admissible
                k = draw(thetas) / lengths[i]
                k = k if abs(k) < 0.95 * lim[i] else 0.5 * lim[i]
            else:
                k = draw(frac) * lim[i]
            phi = draw(st.one_of(st.floats(-7, 7), st.sampled_from([0.0, math.pi / 2, -math.pi, 1e3])))
            row += [k, phi]
        rows.append(row)
    q = np.array(rows, dtype=np.float64).reshape(n, robot.n_config)
    if batch is None:
        q = q[0]
    if coordinates == "curvature":
        q = np.asarray(tdcr.to_curvature(q))
    return q


@st.composite
def any_q(draw, robot, coordinates="kappa_phi"):
    """A q of valid shape: physical, or any finite values; single or a batch of 0–3."""
    batch = draw(st.sampled_from([None, None, 0, 1, 3]))
    if draw(st.booleans()):
        return draw(physical_q(robot, coordinates, batch))
    shape = (robot.n_config,) if batch is None else (batch, robot.n_config)
    return draw(hnp.arrays(np.float64, shape, elements=values))


def bad_shape(n: int):
    def invalid(s):
        return not ((len(s) == 1 and s[0] == n) or (len(s) == 2 and s[1] == n))

    return hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=7).filter(invalid)


@st.composite
def junk_array(draw, n: int):
    """(kind, value) of an array-like that must be refused as argument of item length n."""
    kind = draw(st.sampled_from(["shape", "nonfinite", "dtype", "python"]))
    if kind == "shape":
        shape = draw(bad_shape(n))
        return kind, draw(hnp.arrays(np.float64, shape, elements=moderate))
    if kind == "nonfinite":
        batch = draw(st.sampled_from([None, 1, 3]))
        shape = (n,) if batch is None else (batch, n)
        x = draw(hnp.arrays(np.float64, shape, elements=st.floats(0.01, 1.0)))
        x.flat[draw(st.integers(0, x.size - 1))] = draw(st.sampled_from(NONFINITE))
        return kind, (x if draw(st.booleans()) else x.tolist())
    if kind == "dtype":
        dt = draw(
            st.sampled_from(
                [
                    "complex",
                    "bool",
                    "str",
                    "bytes",
                    "datetime",
                    "timedelta",
                    "object_none",
                    "object_complex",
                    "object_str",
                    "structured",
                    "void",
                ]
            )
        )
        x = {
            "complex": lambda: np.ones(n, complex),  # refused even with zero imaginary parts
            "bool": lambda: np.ones(n, bool),
            "str": lambda: np.array(["0.1"] * n),
            "bytes": lambda: np.array([b"1"] * n),
            "datetime": lambda: np.zeros(n, "M8[s]"),
            "timedelta": lambda: np.zeros(n, "m8[s]"),
            "object_none": lambda: np.array([None] * n, dtype=object),
            "object_complex": lambda: np.array([1j] * n, dtype=object),
            "object_str": lambda: np.array(["abc"] * n, dtype=object),
            "structured": lambda: np.zeros(n, [("a", "f8")]),
            "void": lambda: np.zeros(n, "V8"),
        }[dt]()
        if draw(st.booleans()) and dt in ("complex", "bool", "str", "bytes", "object_none"):
            x = x.tolist()
        return f"dtype:{dt}", x
    py = draw(
        st.sampled_from(
            [
                "none",
                "str",
                "bytes",
                "dict",
                "set",
                "object",
                "scalar",
                "empty_list",
                "ragged",
                "generator",
                "nested_ragged",
            ]
        )
    )
    return f"python:{py}", {
        "none": lambda: None,
        "str": lambda: "abc",
        "bytes": lambda: b"\x00" * 8,
        "dict": lambda: {0: 1.0},
        "set": lambda: {1.0, 2.0},
        "object": lambda: object(),
        "scalar": lambda: 1.5,
        "empty_list": lambda: [],
        "ragged": lambda: [[1.0] * n, [1.0] * (n + 1)],
        "generator": lambda: (float(i) for i in range(n)),
        "nested_ragged": lambda: [1.0, [2.0, 3.0]] + [0.0] * max(n - 2, 0),
    }[py]()


def check_refused(kind: str, f, x, *argnames: str) -> None:
    before = snapshot(x)
    out, err = attempt(f, x)
    assert err is not None, f"{kind} input accepted: {x!r} -> {out!r}"
    assert_names(err, *argnames)
    primary = names(err, argnames[0])  # (an invalid option may be reported first)
    if kind == "nonfinite" and primary:
        assert isinstance(err, ValueError), message(err)
        if np.ndim(x) == 1:  # (in a batch another row may be refused first, e.g. κR ≥ 1)
            assert "finite" in message(err), message(err)
    if kind == "shape" and primary:
        assert isinstance(err, ValueError), message(err)
    if not isinstance(x, type(i for i in ())):
        assert unchanged(x, before)


def same_result(a, b) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and bool(np.array_equal(a, b, equal_nan=True))


def check_layouts(data, f, x: np.ndarray, out, err) -> None:
    """Calls f with another layout of x: same result (or same exception type), inputs
    untouched."""
    lay = layouts(x)
    if x.size == 0:  # a list cannot carry the shape of an empty batch
        for k in ("list", "tuple"):
            lay.pop(k, None)
    name = data.draw(st.sampled_from(sorted(lay)), label="layout")
    y = lay[name]
    before = snapshot(y)
    out2, err2 = attempt(f, y)
    assert unchanged(y, before), f"{name} input mutated"
    if err is None:
        assert err2 is None, f"{name}: raised {err2!r}, float64 gave a result"
        assert same_result(np.asarray(out2), np.asarray(out)), f"{name} result differs"
    else:
        assert err2 is not None and type(err2) is type(err), (name, err, err2)


# ---------------------------------------------------------------------------------------------
# Robot methods of q
# ---------------------------------------------------------------------------------------------
Q_METHODS = [
    "forward",
    "backbone",
    "frame_at",
    "disk_frames",
    "jacobian",
    "jacobian_s",
    "tendon_lengths",
    "tendon_length_jacobian",
]


def q_method(data, robot, name, coords):
    """(callable of q, item shape, is a derivative, extra argument names); the pieces the
    call evaluates are left in ``q_method.pieces`` for the known-bug check."""
    q_method.pieces = None
    m, n, nt = robot.n_segments, robot.n_config, robot.n_tendons
    kw = {"coordinates": coords}
    if name == "forward":
        return (lambda q: robot.forward(q, **kw)), (m + 1, 4, 4), False, ()
    if name == "backbone":
        pps = data.draw(st.sampled_from([None, 1, 2, 7]), label="points_per_segment")
        k = m * (20 if pps is None else pps) + 1
        q_method.pieces = pieces_at(robot, points_per_segment=20 if pps is None else pps)
        return (lambda q: robot.backbone(q, pps, **kw)), (k, 3), False, ()
    if name == "frame_at":
        s = data.draw(
            st.one_of(st.floats(0.0, robot.total_length), st.sampled_from([0.0, robot.total_length])), label="s"
        )
        q_method.pieces = pieces_at(robot, s=s)
        return (lambda q: robot.frame_at(q, s, **kw)), (4, 4), False, ("s",)
    if name == "disk_frames":
        dps = data.draw(st.sampled_from([None, 1, 3]), label="disks_per_segment")
        counts = [dps or s.disks or 0 for s in robot.segments]
        return (
            (lambda q: robot.disk_frames(q, dps, **kw)),
            (1 + sum(counts), 4, 4),
            False,
            ("disks_per_segment", "convention"),
        )
    if name == "jacobian":
        point = data.draw(st.one_of(st.none(), st.integers(0, m)), label="point")
        kind = data.draw(KINDS, label="kind")
        return (lambda q: robot.jacobian(q, point, kind=kind, **kw)), (6, n), True, ()
    if name == "jacobian_s":
        s = data.draw(st.floats(0.0, robot.total_length), label="s")
        kind = data.draw(KINDS, label="kind")
        q_method.pieces = pieces_at(robot, s=s)
        return (lambda q: robot.jacobian(q, s=s, kind=kind, **kw)), (6, n), True, ("s",)
    ref = data.draw(REFS, label="reference")
    if name == "tendon_lengths":
        return (lambda q: robot.tendon_lengths(q, ref, **kw)), (nt,), False, ()
    return (lambda q: robot.tendon_length_jacobian(q, ref, **kw)), (nt, n), True, ()


@fuzz(1500)
@given(data=st.data())
def test_q_methods_valid_shapes(data):
    """Finite results of the documented shape, identical for every layout; or ValueError
    naming q (e.g. κR ≥ 1 for the tendon functions, the paper frame at κ = 0 in curvature
    coordinates)."""
    case("q_methods_valid_shapes")
    robot = data.draw(robots(), label="robot")
    coords = data.draw(COORDS, label="coordinates")
    name = data.draw(st.sampled_from(Q_METHODS), label="method")
    f, item, derivative, extra = q_method(data, robot, name, coords)
    q = data.draw(any_q(robot, coords), label="q")
    note(f"exact q = {q.tolist()!r}, segments = {robot.segments!r}")
    q0 = q.copy()
    out, err = attempt(f, q)
    assert np.array_equal(q, q0)
    if err is not None:
        assert isinstance(err, ValueError), message(err)
        assert_names(err, "q", *extra)
    else:
        assert out.dtype == np.float64 and out.shape == q.shape[:-1] + item, (out.shape, item)
        bug = known_nan_region(robot, q, coords, paper_curvature_derivative=derivative, pieces=q_method.pieces)
        finite_or_known(out, bug, name)
    check_layouts(data, f, q, out, err)


@fuzz(900)
@given(data=st.data())
def test_q_methods_refuse_junk(data):
    """Wrong shapes, dtypes, non-finite values and non-arrays: ValueError/TypeError naming q."""
    case("q_methods_refuse_junk")
    robot = data.draw(robots(max_segments=2), label="robot")
    name = data.draw(st.sampled_from(Q_METHODS), label="method")
    f, _, _, extra = q_method(data, robot, name, data.draw(COORDS))
    kind, x = data.draw(junk_array(robot.n_config), label="q")
    check_refused(kind, f, x, "q", *extra)


# ---------------------------------------------------------------------------------------------
# Robot methods of tendon lengths
# ---------------------------------------------------------------------------------------------
L_METHODS = ["configuration", "actuation_jacobian", "tendon_jacobian"]
TOLERANCES = st.one_of(
    st.just(None),
    st.sampled_from([1e-12, 1e-6, 1e-3, 0.5, 10.0, 1e300]),
    st.sampled_from([0.0, -1e-6, math.nan, math.inf, 5e-324]),
)


def l_method(data, robot, name, ref):
    m, n, nt = robot.n_segments, robot.n_config, robot.n_tendons
    tol = data.draw(TOLERANCES, label="tolerance")
    kw = {} if tol is None else {"tolerance": tol}
    if name == "configuration":
        coords = data.draw(COORDS, label="coordinates")
        return (lambda l: robot.configuration(l, ref, coordinates=coords, **kw)), (n,), coords, False
    if name == "actuation_jacobian":
        coords = data.draw(COORDS, label="coordinates")
        return (lambda l: robot.actuation_jacobian(l, ref, coordinates=coords, **kw)), (n, nt), coords, True
    point = data.draw(st.one_of(st.none(), st.integers(0, m)), label="point")
    kind = data.draw(KINDS, label="kind")
    return ((lambda l: robot.tendon_jacobian(l, point, kind=kind, reference=ref, **kw)), (6, nt), "kappa_phi", True)


@st.composite
def lengths_for(draw, robot, ref):
    q = draw(physical_q(robot, batch=draw(st.sampled_from([None, None, 0, 2]))))
    try:
        l = np.asarray(robot.tendon_lengths(q, ref))
    except ValueError:
        l = np.asarray(robot.tendon_lengths(np.zeros_like(q), ref))
    how = draw(st.sampled_from(["exact", "scale", "one", "special", "wild"]))
    l = l.copy()
    if l.size and how == "scale":
        l *= 1.0 + draw(st.sampled_from([1e-12, 1e-7, -1e-7, 1e-3, 0.1, -0.5]))
    elif l.size and how == "one":
        l.flat[draw(st.integers(0, l.size - 1))] *= 1.0 + draw(st.sampled_from([1e-9, 1e-4, -0.3]))
    elif l.size and how == "special":
        l.flat[draw(st.integers(0, l.size - 1))] = draw(st.sampled_from(SPECIAL))
    elif l.size and how == "wild":
        l = draw(hnp.arrays(np.float64, l.shape, elements=values))
    return l


@fuzz(1200)
@given(data=st.data())
def test_length_methods(data):
    """configuration / actuation_jacobian / tendon_jacobian of (perturbed, wild) tendon
    lengths: finite results or ValueError naming lengths (or tolerance); same for every
    layout."""
    case("length_methods")
    robot = data.draw(robots(), label="robot")
    ref = data.draw(REFS, label="reference")
    name = data.draw(st.sampled_from(L_METHODS), label="method")
    f, item, _coords, derivative = l_method(data, robot, name, ref)
    l = data.draw(lengths_for(robot, ref), label="lengths")
    out, err = attempt(f, l)
    if err is not None:
        assert isinstance(err, ValueError), message(err)
        assert_names(err, "lengths", "tolerance")
    else:
        assert out.shape == l.shape[:-1] + item and out.dtype == np.float64
        bug = None
        if not all_finite(out):
            # the configuration the lengths imply may lie in a known bug's region
            qc, e = attempt(robot.configuration, l, ref, coordinates="curvature", tolerance=0.5)
            if e is None:
                bug = known_nan_region(robot, qc, "curvature", paper_curvature_derivative=derivative)
            if bug is None and derivative and np.min(np.abs(l), initial=1.0) < 1e-290:
                bug = "B20"  # (nearly) vanishing lengths accepted under a large tolerance
        finite_or_known(out, bug, name)
    check_layouts(data, f, l, out, err)


@fuzz(400)
@given(data=st.data())
def test_length_methods_refuse_junk(data):
    case("length_methods_refuse_junk")
    robot = data.draw(robots(max_segments=2), label="robot")
    name = data.draw(st.sampled_from(L_METHODS), label="method")
    f, _, _, _ = l_method(data, robot, name, data.draw(REFS))
    kind, x = data.draw(junk_array(robot.n_tendons), label="lengths")
    check_refused(kind, f, x, "lengths", "tolerance")


# ---------------------------------------------------------------------------------------------
# Options of the Robot methods
# ---------------------------------------------------------------------------------------------
def junk_scalars():
    return st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-5, 60),
        st.sampled_from([2**64, -(2**64), 2**100]),
        st.floats(allow_nan=True, allow_infinity=True),
        st.sampled_from(["", "x", "1", "tip"]),
        st.sampled_from([1j, b"1", [1], (1,), np.int64(2), np.float64(0.1), np.array(1), np.array([1.0])]),
    )


OPTIONS = {
    # option: (callable(robot, q, value), valid-value strategy)
    "coordinates": (
        lambda r, q, v: r.forward(q, coordinates=v),
        st.sampled_from(["kappa_phi", "curvature", "Curvature", "xy"]),
    ),
    "kind": (lambda r, q, v: r.jacobian(q, kind=v), st.sampled_from(["hybrid", "spatial", "body", "world"])),
    "reference": (lambda r, q, v: r.tendon_lengths(q, v), st.sampled_from(["segment", "base", "motor"])),
    "point": (lambda r, q, v: r.jacobian(q, v), st.integers(-3, 8)),
    "s": (lambda r, q, v: r.frame_at(q, v), st.floats(-1.0, 40.0)),
    "s_jacobian": (lambda r, q, v: r.jacobian(q, s=v), st.floats(-1.0, 40.0)),
    "points_per_segment": (lambda r, q, v: r.backbone(q, v), st.integers(-3, 60)),
    "disks_per_segment": (lambda r, q, v: r.disk_frames(q, v), st.integers(-3, 60)),
    "tolerance": (
        lambda r, q, v: r.configuration(r.tendon_lengths(q, "segment"), "segment", tolerance=v),
        st.floats(allow_nan=True),
    ),
    # out=: "fresh" is a new array of the right shape (the result must equal the allocating call)
    "out": (lambda r, q, v: _with_out(r.forward, q, v, (r.n_segments + 1, 4, 4)), st.sampled_from(["fresh"])),
    "out_jacobian": (lambda r, q, v: _with_out(r.jacobian, q, v, (6, 2 * r.n_segments)), st.sampled_from(["fresh"])),
}


def _with_out(f, q, v, shape):
    if isinstance(v, str) and v == "fresh":
        out = np.full(shape, np.nan)
        res = f(q, out=out)
        assert res is out
        np.testing.assert_array_equal(out, f(q))
        return out
    return f(q, out=v)


@fuzz(900)
@given(data=st.data())
def test_options(data):
    """Every option with valid, out-of-range and wrongly typed values: a result (finite) or
    ValueError/TypeError naming the option."""
    case("options")
    robot = data.draw(robots(max_segments=3, convention="torsion_free"), label="robot")
    opt = data.draw(st.sampled_from(sorted(OPTIONS)), label="option")
    f, valid = OPTIONS[opt]
    v = data.draw(st.one_of(valid, junk_scalars()), label="value")
    q = data.draw(physical_q(robot), label="q")
    out, err = attempt(f, robot, q, v)
    argname = {"s_jacobian": "s", "out_jacobian": "out"}.get(opt, opt)
    if err is not None:
        # q is physical (|κ|R < 1) but a disk robot may still refuse it (δ ≥ π, ERRATA S5)
        also = {"s": ("point",), "point": ("s",), "tolerance": ("lengths",)}.get(argname, ())
        assert_names(err, argname, "q", *also)
    else:
        pieces = None
        if opt in ("s", "s_jacobian") and isinstance(v, (float, int)) and math.isfinite(v):
            pieces = pieces_at(robot, s=float(v))
        elif opt == "points_per_segment" and isinstance(v, int) and v > 0:
            pieces = pieces_at(robot, points_per_segment=int(v))
        finite_or_known(out, known_nan_region(robot, q, pieces=pieces), opt)


# ---------------------------------------------------------------------------------------------
# Construction: Segment, Robot, Robot.uniform, pickling, properties
# ---------------------------------------------------------------------------------------------
SEGMENT_ARGS = {
    "length": st.one_of(st.floats(1e-6, 10.0), st.sampled_from([0.0, -0.2, math.nan, math.inf, 5e-324, 1e300])),
    "tendon_radius": st.one_of(st.floats(1e-7, 1.0), st.sampled_from([0.0, -0.01, math.nan, -math.inf])),
    "tendon_angles": st.one_of(
        st.none(),
        st.lists(st.floats(-10, 10), min_size=0, max_size=7),
        st.sampled_from([[0.0, 1.0, 1.0], [0.0, 1.0, 1.0 + 2 * math.pi], [0, 1, math.nan], [[0.0, 1.0, 2.0]]]),
        hnp.arrays(np.float64, st.integers(3, 6), elements=st.floats(0, 6.3), unique=True),
    ),
    "disks": st.one_of(st.none(), st.integers(-2, 40)),
    "radius": st.one_of(st.none(), st.floats(1e-6, 1.0), st.sampled_from([0.0, -1.0, math.nan])),
    "max_curvature": st.one_of(st.none(), st.floats(1e-3, 1e4), st.sampled_from([0.0, -5.0, math.inf])),
    "stroke": st.one_of(
        st.none(),
        st.tuples(st.floats(-0.1, 0.05), st.floats(-0.05, 0.1)),
        st.sampled_from([(0.0, 0.0), (math.nan, 0.1), [-0.01, 0.01], (-0.01,)]),
    ),
}


@fuzz(800)
@given(data=st.data())
def test_segment_constructor(data):
    """Segment(...) with each argument valid, out of range or of a wrong type: a Segment
    whose attributes echo the arguments and that pickles, or ValueError/TypeError naming one
    of the arguments."""
    case("segment_constructor")
    kw = {}
    junk = set()
    for arg, strat in SEGMENT_ARGS.items():
        if arg not in ("length", "tendon_radius") and data.draw(st.booleans()):
            continue
        if data.draw(st.integers(0, 6)) == 0:
            kw[arg] = data.draw(junk_scalars(), label=arg)
            junk.add(arg)
        else:
            kw[arg] = data.draw(strat, label=arg)
    seg, err = attempt(tdcr.Segment, **kw)
    if err is not None:
        assert_names(err, *kw)
        return
    assert seg.length == float(kw["length"]) and math.isfinite(seg.length) and seg.length > 0
    assert seg.tendon_radius == float(kw["tendon_radius"]) and seg.tendon_radius > 0
    assert seg.n_tendons == len(seg.tendon_angles) >= 3
    assert all(math.isfinite(a) for a in seg.tendon_angles)
    assert pickle.loads(pickle.dumps(seg)) == seg
    tdcr.Robot([seg]).forward(np.zeros(2))


@fuzz(300)
@given(data=st.data())
def test_robot_constructors(data):
    case("robot_constructors")
    conv = data.draw(
        st.one_of(st.sampled_from(["torsion_free", "paper", "Paper", ""]), junk_scalars()), label="convention"
    )
    if data.draw(st.booleans()):
        segs = data.draw(st.lists(st.one_of(segments(), junk_scalars()), max_size=4), label="segments")
        if data.draw(st.booleans()):
            segs = tuple(segs)
        r, err = attempt(tdcr.Robot, segs, conv)
        if err is not None:
            assert_names(err, "segments", "convention", *(f"segments[{i}]" for i in range(len(segs))))
            return
    else:
        n = data.draw(st.one_of(st.integers(-2, 6), junk_scalars()), label="n_segments")
        L = data.draw(SEGMENT_ARGS["length"], label="length")
        R = data.draw(SEGMENT_ARGS["tendon_radius"], label="tendon_radius")
        r, err = attempt(tdcr.Robot.uniform, n, L, R, convention=conv)
        if err is not None:
            assert_names(err, "n_segments", "length", "tendon_radius", "convention")
            return
    assert isinstance(r, tdcr.Robot) and r.convention in ("torsion_free", "paper")
    assert r.n_config == 2 * r.n_segments == 2 * len(r.segments)
    assert r.n_tendons == sum(s.n_tendons for s in r.segments)
    assert math.isclose(r.total_length, sum(s.length for s in r.segments), rel_tol=1e-15)
    r2 = pickle.loads(pickle.dumps(r))
    q = np.linspace(-1, 1, r.n_config)
    assert type(r2) is type(r) and r2.convention == r.convention
    assert same_result(r2.forward(q), r.forward(q))


# ---------------------------------------------------------------------------------------------
# to_curvature / to_kappa_phi
# ---------------------------------------------------------------------------------------------
@fuzz(600)
@given(data=st.data())
def test_conversions(data):
    case("conversions")
    fn = data.draw(st.sampled_from([tdcr.to_curvature, tdcr.to_kappa_phi]), label="fn")
    m = data.draw(st.integers(1, 4))
    if data.draw(st.integers(0, 3)) == 0:
        kind, x = data.draw(junk_array(2 * m), label="q")
        if kind == "shape" and x.ndim in (1, 2) and x.shape[-1] % 2 == 0 and x.shape[-1] > 0:
            return  # any even number of values is valid here
        check_refused(kind, fn, x, "q")
        return
    batch = data.draw(st.sampled_from([None, 0, 1, 4]))
    x = data.draw(hnp.arrays(np.float64, (2 * m,) if batch is None else (batch, 2 * m), elements=values), label="q")
    out, err = attempt(fn, x)
    if err is not None:  # only an overflowing κ = hypot(κx, κy) may be refused (B5, fixed)
        assert fn is tdcr.to_kappa_phi and known_conversion_overflow(x), message(err)
        assert isinstance(err, ValueError)
        assert_names(err, "q")
        return
    assert out.shape == x.shape and out.dtype == np.float64
    bug = known_conversion_overflow(x) if fn is tdcr.to_kappa_phi else None
    finite_or_known(out, bug, fn.__name__)
    if fn is tdcr.to_kappa_phi and all_finite(out):
        assert np.all(out[..., 0::2] >= 0) and np.all(np.abs(out[..., 1::2]) <= math.pi)
        if np.all(np.abs(x) < 1e300):  # round trip, where the products cannot overflow
            back = tdcr.to_curvature(out)
            scale = np.maximum(np.repeat(out[..., 0::2], 2, axis=-1), 1e-300)
            # φ near ±π carries an absolute rounding of ~ulp(π) = 4.4e-16, i.e. κ·4.4e-16
            assert np.all(np.abs(back - x) <= 2e-15 * scale + 1e-320)
    check_layouts(data, fn, x, out, err)


# ---------------------------------------------------------------------------------------------
# Inverse kinematics, workspace, manipulability
# ---------------------------------------------------------------------------------------------
INT_OPTION = st.one_of(st.integers(-2, 12), st.sampled_from([True, 1.5, "3", None, 2**64, -(2**70)]))


@st.composite
def ik_target(draw, robot):
    kind = draw(st.sampled_from(["reachable", "near", "wild", "pose", "pose_bad", "batch"]))
    q = draw(physical_q(robot))
    tip = np.asarray(robot.forward(q))[-1]
    if kind == "reachable":
        return kind, tip[:3, 3].copy()
    if kind == "near":
        return kind, tip[:3, 3] + draw(hnp.arrays(np.float64, 3, elements=st.floats(-0.1, 0.1))) * robot.total_length
    if kind == "wild":
        return kind, draw(hnp.arrays(np.float64, 3, elements=values))
    if kind == "pose":
        return kind, tip.copy()
    if kind == "pose_bad":
        t = tip.copy()
        t.flat[draw(st.integers(0, 15))] += draw(st.sampled_from([1e-3, 1.0, -2.0, 1e300]))
        return kind, t
    qs = draw(physical_q(robot, batch=draw(st.integers(0, 3))))
    return kind, np.asarray(robot.forward(qs))[:, -1, :3, 3].copy() if len(qs) else np.zeros((0, 3))


def check_ik_result(robot, res, target, tol, task, coordinates):
    batch = np.ndim(res.converged) == 1
    qs = np.atleast_2d(res.q)
    assert qs.shape[-1] == robot.n_config
    assert all_finite(res.q, res.tendon_lengths, res.position_error), res
    assert np.all(np.asarray(res.position_error) >= 0)
    tg = np.asarray(target, dtype=np.float64)
    if tg.shape[-2:] == (4, 4):
        assert all_finite(res.orientation_error)
    else:
        assert np.all(np.isnan(res.orientation_error))  # documented: NaN for a bare position
    tg = tg.reshape((-1,) + tg.shape[(1 if batch else 0) :])
    conv = np.atleast_1d(res.converged)
    perr = np.atleast_1d(res.position_error)
    for i in range(qs.shape[0]):
        tip = np.asarray(robot.forward(qs[i], coordinates=coordinates))[-1]
        want = tg[i][:3, 3] if tg[i].shape == (4, 4) else tg[i]
        err = float(np.linalg.norm(tip[:3, 3] - want))
        # the reported error is the true one: never a false convergence
        assert abs(err - perr[i]) <= 1e-9 * max(1.0, err) + 1e-12 * robot.total_length, (err, perr[i])
        if conv[i]:
            assert perr[i] <= tol
        lengths = np.atleast_2d(res.tendon_lengths)[i]
        want_l = robot.tendon_lengths(qs[i], "base", coordinates=coordinates)
        assert np.allclose(lengths, want_l, rtol=1e-12, atol=1e-15)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@fuzz(500)
@given(data=st.data())
def test_inverse_kinematics(data):
    """IK of reachable, unreachable, wild and invalid targets with valid and junk options:
    finite fields whose errors are the true errors (never a false convergence), or
    ValueError/TypeError naming the argument."""
    case("inverse_kinematics")
    robot = data.draw(robots(max_segments=3), label="robot")
    _kind, target = data.draw(ik_target(robot), label="target")
    task = data.draw(st.sampled_from(["position", "position", "pose", "Pose"]), label="task")
    kw = {"task": task, "max_iterations": 15, "restarts": 1}
    if data.draw(st.booleans()):
        opt = data.draw(
            st.sampled_from(["tol", "max_iterations", "restarts", "seed", "coordinates", "q0"]), label="option"
        )
        kw[opt] = data.draw(
            {
                "tol": st.one_of(
                    st.sampled_from([1e-9, 1e-3, 1e300, 5e-324]),
                    st.sampled_from([0.0, -1.0, math.nan, math.inf, "1e-6", None]),
                ),
                "max_iterations": st.one_of(st.integers(-1, 15), INT_OPTION),
                "restarts": st.one_of(st.integers(-1, 2), INT_OPTION),
                "seed": st.one_of(st.integers(0, 2**64 - 1), INT_OPTION),
                "coordinates": st.sampled_from(["kappa_phi", "curvature", "xyz", None]),
                "q0": st.one_of(
                    physical_q(robot),
                    hnp.arrays(np.float64, robot.n_config, elements=values),
                    st.sampled_from([None, [0.0], "abc", np.zeros(robot.n_config, complex)]),
                ),
            }[opt],
            label=opt,
        )
        if opt in ("max_iterations", "restarts") and isinstance(kw[opt], int) and kw[opt] > 15:
            kw[opt] = 15  # keep it fast
    if kw.get("max_iterations") is True:
        kw["max_iterations"] = 15
    before = snapshot(target)
    fn = data.draw(st.sampled_from(["function", "method"]))
    call = tdcr.ik.inverse_kinematics if fn == "function" else (lambda r, *a, **k: r.inverse_kinematics(*a, **k))
    try:
        res, err = attempt(call, robot, target, **kw)
    except AssertionError as exc:
        if isinstance(exc.__cause__, OverflowError) and any(
            isinstance(v, int) and not isinstance(v, bool) and not (-(2**63) <= v < 2**63 and (v >= 0 or k != "seed"))
            for k, v in kw.items()
        ):
            hit("B6")
            return
        raise
    assert unchanged(target, before)
    if err is not None:
        if "q0" in kw and not names(err, "target", "task", *kw) and names(err, "q"):
            hit("B21")  # an out-of-range q0 is reported as "q"
            return
        assert_names(err, "target", "task", *kw)
        return
    if not all_finite(res.q, res.tendon_lengths, res.position_error):
        q0 = kw.get("q0")
        bug = None
        if q0 is not None:
            bug = known_nan_region(robot, np.asarray(q0, dtype=float), kw.get("coordinates") or "kappa_phi")
        if np.any(np.abs(np.asarray(target, dtype=float)) > 1e307):
            bug = "B7"
        if bug:
            hit(bug)
            return
    check_ik_result(robot, res, target, kw.get("tol", 1e-6), task, kw.get("coordinates") or "kappa_phi")


@fuzz(250)
@given(data=st.data())
def test_workspace(data):
    case("workspace")
    robot = data.draw(robots(max_segments=3), label="robot")
    samples = data.draw(st.one_of(st.integers(-1, 40), st.sampled_from([True, 2.0, "10", None])), label="samples")
    seed = data.draw(st.one_of(st.integers(0, 2**64 - 1), st.sampled_from([-1, 2**64, 1.5, "0", None])), label="seed")
    try:
        ws, err = attempt(tdcr.workspace, robot, samples, seed)
    except AssertionError as exc:
        if isinstance(exc.__cause__, OverflowError) and isinstance(seed, int) and not 0 <= seed < 2**64:
            hit("B6")
            return
        raise
    if err is not None:
        assert_names(err, "samples", "seed")
        return
    n = len(ws)
    assert ws.q.shape == (n, robot.n_config) and ws.points.shape == (n, 3)
    assert ws.orientations.shape == (n, 3, 3) and ws.manipulability.shape == (n,)
    assert all_finite(ws.q, ws.points, ws.orientations, ws.manipulability)
    assert np.all(ws.manipulability >= 0) and np.all(ws.condition >= 1 - 1e-12)  # ∞ allowed
    again = tdcr.workspace(robot, samples, seed)
    assert same_result(again.points, ws.points)  # seeded: reproducible


@fuzz(500)
@given(data=st.data())
def test_manipulability(data):
    case("manipulability")
    robot = data.draw(robots(max_segments=3), label="robot")
    coords = data.draw(COORDS, label="coordinates")
    kind = data.draw(st.sampled_from(["position", "hybrid", "Position", None]), label="kind")
    if data.draw(st.integers(0, 4)) == 0:
        jk, x = data.draw(junk_array(robot.n_config), label="q")
        check_refused(
            jk, lambda v: tdcr.manipulability(robot, v, kind or "position", coordinates=coords), x, "q", "kind"
        )
        return
    q = data.draw(any_q(robot, coords), label="q")
    note(f"exact q = {q.tolist()!r}, segments = {robot.segments!r}")
    # a NaN Jacobian makes the SVD loop forever (B8): look at the Jacobian before calling
    x, e = attempt(tdcr.to_curvature, q) if coords == "kappa_phi" else (q, None)
    if e is None and x.size:
        j, e = attempt(robot.jacobian, x, coordinates="curvature")
        if e is None and not all_finite(j):
            finite_or_known(j, known_nan_region(robot, q, coords, paper_curvature_derivative=True), "jacobian")
            hit("B8")
            return
    out, err = attempt(tdcr.manipulability, robot, q, kind, coordinates=coords)
    if err is not None:
        assert_names(err, "q", "kind")
        return
    y, c = np.asarray(out.yoshikawa), np.asarray(out.condition)
    assert y.shape == c.shape == q.shape[:-1]
    if (
        not all_finite(y)
        and robot.convention == "paper"
        and np.any((_kappa(robot, q, coords) > 0) & (_kappa(robot, q, coords) < 1e-140))
    ):
        hit("B14")  # the SVD of a Jacobian with 1/κ ≈ 1e150+ entries returns NaN
        return
    assert all_finite(y) and np.all(y >= 0)
    assert np.all((c >= 1 - 1e-12) | np.isinf(c)) and not np.any(np.isnan(c))


def _kappa(robot, q, coords):
    q = np.asarray(q, dtype=float).reshape(-1, robot.n_config)
    return np.hypot(q[:, 0::2], q[:, 1::2]) if coords == "curvature" else np.abs(q[:, 0::2])


# ---------------------------------------------------------------------------------------------
# DCM step and planner (needs tdcr.plan_dcm / tdcr.dcm_step)
# ---------------------------------------------------------------------------------------------


@fuzz(700)
@given(data=st.data())
def test_dcm_step(data):
    """dcm_step with valid, wild and junk arguments: finite q̇ (2m,) or ValueError/TypeError
    naming the argument; layouts of q give the same result."""
    case("dcm_step")
    robot = data.draw(robots(max_segments=4), label="robot")
    m = robot.n_segments
    coords = data.draw(COORDS, label="coordinates")
    task = data.draw(st.sampled_from(["position", "position", "pose", "orientation"]), label="task")
    rows = 6 if task == "pose" else 3
    q = data.draw(
        st.one_of(physical_q(robot, coords), hnp.arrays(np.float64, robot.n_config, elements=values)), label="q"
    )
    v = data.draw(
        st.one_of(
            hnp.arrays(np.float64, rows, elements=st.floats(-1, 1)), hnp.arrays(np.float64, rows, elements=values)
        ),
        label="tip_velocity",
    )
    kw = {
        "task": task,
        "coordinates": coords,
        "damping": data.draw(
            st.one_of(
                st.sampled_from([0.0, 1e-4, 1e-2]), st.floats(0, 1e3), st.sampled_from([-1.0, math.nan, math.inf])
            ),
            label="damping",
        ),
        "method": data.draw(st.sampled_from(["paper", "task_priority", "none"]), label="method"),
    }
    if m > 1 and data.draw(st.booleans()):
        pts = data.draw(st.lists(st.integers(1, m - 1), min_size=1, max_size=3), label="points")
        kw["points"] = pts
        kw["point_velocities"] = data.draw(
            hnp.arrays(np.float64, (len(pts), 3), elements=st.floats(-1, 1)), label="point_velocities"
        )
        if data.draw(st.booleans()):
            kw["alphas"] = data.draw(hnp.arrays(np.float64, len(pts), elements=st.floats(-5, 5)), label="alphas")
    if data.draw(st.integers(0, 4)) == 0:  # one junk argument
        arg = data.draw(
            st.sampled_from(["q", "tip_velocity", "points", "point_velocities", "alphas"]), label="junk_arg"
        )
        n = {"q": robot.n_config, "tip_velocity": rows, "points": 1, "point_velocities": 3, "alphas": 1}[arg]
        _jk, x = data.draw(junk_array(n), label="junk")
        if arg == "q":
            q = x
        elif arg == "tip_velocity":
            v = x
        else:
            kw[arg] = x
    f = lambda qq: tdcr.dcm_step(robot, qq, v, **kw)  # noqa: E731
    out, err = attempt(f, q)
    if err is not None:
        if not names(err, "q", "tip_velocity", *kw) and names(err, "alphas") and "overflows" in message(err):
            hit("B9")  # an overflow caused by tip_velocity is reported as "alphas"
            return
        assert_names(err, "q", "tip_velocity", *kw)
        return
    out = np.asarray(out)
    assert out.shape == (robot.n_config,) and out.dtype == np.float64
    if not all_finite(out):
        bug = known_nan_region(robot, q, coords, paper_curvature_derivative=True)
        big = max(
            [float(np.max(np.abs(v)))]
            + [float(np.max(np.abs(np.asarray(kw[k])), initial=0)) for k in ("point_velocities", "alphas") if k in kw]
        )
        if bug is None and big > 1e150:
            bug = "B9"  # overflow of huge velocities
        finite_or_known(out, bug, "dcm_step")
    check_layouts(data, f, np.asarray(q), out, err)


@st.composite
def plan_problem(draw):
    robot = draw(robots(max_segments=4, convention="torsion_free"))
    q0 = draw(physical_q(robot))
    tip = np.asarray(robot.forward(q0))[-1, :3, 3]
    T = draw(st.integers(2, 12))
    step = draw(hnp.arrays(np.float64, 3, elements=st.floats(-0.02, 0.02))) * robot.total_length
    path = tip + np.outer(np.linspace(0, 1, T), step)
    return robot, q0, path


def _real_number(v) -> bool:
    if isinstance(v, np.ndarray) and v.ndim == 0:
        v = v[()]
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def valid_plan_option(name, v, kw) -> bool:
    """Whether the junk value ``v`` drawn for plan_dcm's ``name`` is in fact valid."""
    if name in ("dt", "gain", "damping", "margin", "influence", "repulsion_speed", "alpha_max"):
        if not _real_number(v) or not math.isfinite(float(v)):
            return False
        x = float(v)
        if name == "dt":
            return x > 0
        if name == "influence":
            return x > kw.get("margin", 0.01)
        if name == "margin":
            return 0 <= x < kw.get("influence", 0.08)
        return x >= 0
    if name == "tip_path":  # a path of one sample
        return isinstance(v, np.ndarray) and v.shape == (1, 3) and all_finite(v)
    if name == "points":  # a valid list of frame indices, e.g. [1] or (1,)
        return isinstance(v, (list, tuple)) and all(_real_number(p) and not isinstance(p, float) for p in v)
    if name == "alphas":  # an array-like of real scale factors of the right length
        return bool(np.ndim(v) >= 1) and all_finite(v)
    return False


@fuzz(300)
@given(data=st.data())
def test_plan_dcm(data):
    """Short plans with valid, wild and junk arguments: a Plan of finite per-step arrays (NaN
    orientation error only where the orientation is free, +inf clearance without obstacles),
    or ValueError/TypeError naming the argument."""
    case("plan_dcm")
    robot, q0, path = data.draw(plan_problem(), label="problem")
    m = robot.n_segments
    kw = {"dt": data.draw(st.one_of(st.sampled_from([0.01, 0.1]), st.floats(1e-6, 10)), label="dt")}
    if m > 1 and data.draw(st.booleans()):
        kw["points"] = data.draw(st.lists(st.integers(1, m - 1), min_size=1, max_size=2, unique=True), label="points")
        if data.draw(st.booleans()):
            kw["alphas"] = data.draw(
                hnp.arrays(np.float64, len(kw["points"]), elements=st.floats(-5, 5)), label="alphas"
            )
    if data.draw(st.booleans()):
        c = np.asarray(robot.forward(q0))[max(1, m // 2), :3, 3]
        kw["obstacles"] = [tdcr.Sphere(c + np.array([0.0, 0.3, 0.0]) * robot.total_length, 0.1 * robot.total_length)]
    for opt, strat in (
        ("gain", st.floats(0, 50)),
        ("damping", st.sampled_from([0.0, 1e-4, 1e-2])),
        ("hold_orientation", st.booleans()),
        ("method", st.sampled_from(["paper", "task_priority"])),
        ("coordinates", st.sampled_from(["kappa_phi", "curvature"])),
    ):
        if data.draw(st.booleans()):
            kw[opt] = data.draw(strat, label=opt)
    if kw.get("coordinates") == "curvature":
        q0 = np.asarray(tdcr.to_curvature(q0))
    junk = None
    if data.draw(st.integers(0, 3)) == 0:
        junk = data.draw(
            st.sampled_from(
                [
                    "q0",
                    "tip_path",
                    "dt",
                    "gain",
                    "damping",
                    "margin",
                    "influence",
                    "repulsion_speed",
                    "alpha_max",
                    "method",
                    "coordinates",
                    "alphas",
                    "points",
                ]
            ),
            label="junk_arg",
        )
        if junk == "q0":
            q0 = data.draw(junk_array(robot.n_config), label="junk")[1]
        elif junk == "tip_path":
            path = data.draw(
                st.one_of(
                    junk_array(3).map(lambda t: t[1]),
                    st.sampled_from([np.zeros((1, 3)), np.zeros((0, 3)), np.full((3, 3), 1e300)]),
                ),
                label="junk",
            )
        else:
            kw[junk] = data.draw(junk_scalars(), label="junk")
    before_q0, before_path = snapshot(q0), snapshot(path)
    try:
        plan, err = attempt(tdcr.plan_dcm, robot, q0, path, **kw)
    except AssertionError:
        # B10 (fixed): the Python wrapper let numpy/AttributeError messages through unnamed
        if junk in ("q0", "tip_path", "dt", "points", "obstacles") or (
            junk in kw and junk in ("gain", "damping", "margin", "influence", "repulsion_speed", "alpha_max")
        ):
            hit("B10")
            return
        raise
    if not isinstance(q0, type(i for i in ())):
        assert unchanged(q0, before_q0)
    assert unchanged(path, before_path)
    if err is not None:
        if not names(err, "q0", "tip_path", "robot", *kw):
            if names(err, "damping") and np.max(np.abs(np.asarray(path, dtype=float)), initial=0) > 1e150:
                hit("B15")  # a far path is reported as a damping problem
                return
            if junk is not None:
                hit("B10")
                return
            if names(err, "q"):
                hit("B12")  # a q0 the tendon law refuses is reported as "q"
                return
        assert_names(err, "q0", "tip_path", *kw)
        return
    if junk is not None:
        # accepted junk must have been a valid value after all (since the B10 fix)
        assert valid_plan_option(junk, q0 if junk == "q0" else path if junk == "tip_path" else kw[junk], kw), (
            f"{junk}={kw.get(junk)!r} accepted"
        )
    T = np.asarray(path).shape[0]
    assert plan.q.shape == (T, m * 2) and plan.t.shape == (T,)
    if not all_finite(plan.tip_position_error) and np.max(np.abs(np.asarray(path, dtype=float))) > 1e150:
        hit("B15")  # |tip − target| overflows for a far (finite) path
        return
    assert all_finite(plan.t, plan.q, plan.tendon_lengths, plan.tip_position_error, plan.alphas)
    if not kw.get("hold_orientation"):
        assert np.all(np.isnan(plan.tip_orientation_error))
    else:
        assert all_finite(plan.tip_orientation_error)
    if not kw.get("obstacles"):
        assert np.all(np.isposinf(plan.clearance))
    else:
        assert all_finite(plan.clearance)
    assert np.allclose(plan.target, path)


# ---------------------------------------------------------------------------------------------
# Obstacles, to_mjcf, sweep
# ---------------------------------------------------------------------------------------------
@pytest.mark.filterwarnings("ignore:Casting complex values")
@fuzz(300)
@given(data=st.data())
def test_obstacles(data):
    case("obstacles")
    cls = data.draw(st.sampled_from([tdcr.Sphere, tdcr.Capsule, tdcr.Box]))
    vec = st.one_of(
        hnp.arrays(np.float64, 3, elements=st.floats(-1, 1)),
        st.lists(st.floats(-1, 1), min_size=3, max_size=3),
        junk_array(3).map(lambda t: t[1]),
    )
    pos = st.one_of(st.floats(1e-3, 1.0), junk_scalars())
    if cls is tdcr.Sphere:
        kw = {"center": data.draw(vec), "radius": data.draw(pos)}
    elif cls is tdcr.Capsule:
        kw = {"a": data.draw(vec), "b": data.draw(vec), "radius": data.draw(pos)}
    else:
        kw = {
            "center": data.draw(vec),
            "half_extents": data.draw(vec),
            "rotation": data.draw(
                st.one_of(
                    st.none(),
                    st.just(np.eye(3)),
                    st.just(np.diag([1.0, -1.0, -1.0])),
                    st.just(2 * np.eye(3)),
                    st.just(np.eye(3) * 1j),
                    st.just("x"),
                )
            ),
        }
    before = {k: snapshot(v) for k, v in kw.items()}
    try:
        o, err = attempt(cls, **kw)
    except AssertionError as exc:
        if isinstance(exc.__cause__, COMPLEX_WARNING):
            hit("B11")
            return
        raise
    for k, v in kw.items():
        if not isinstance(v, type(i for i in ())):
            assert unchanged(v, before[k])
    if err is not None:
        if not names(err, *kw):
            hit("B11")  # numpy's conversion message, without the argument's name
            return
        return
    for k in kw:
        if k != "rotation":
            assert all_finite(getattr(o, k))
    if any(np.iscomplexobj(v) for v in kw.values() if isinstance(v, np.ndarray)):
        hit("B11")  # complex input accepted, imaginary part dropped


@fuzz(150)
@given(data=st.data())
def test_to_mjcf(data):
    case("to_mjcf")
    robot = data.draw(robots(max_segments=2), label="robot")
    opt = data.draw(
        st.sampled_from(
            [
                "disks_per_segment",
                "bending_stiffness",
                "actuation",
                "disk_mass",
                "disk_radius",
                "timestep",
                "kp",
                "max_tension",
                "disk_thickness",
                "armature",
                "damping",
            ]
        ),
        label="option",
    )
    v = data.draw(st.one_of(junk_scalars(), st.lists(st.floats(-1, 1), max_size=3)), label="value")
    if opt == "disks_per_segment" and isinstance(v, int) and not isinstance(v, bool) and v > 60:
        v = 60
    xml, err = attempt(robot.to_mjcf, **{opt: v})
    if err is not None:
        if not names(err, opt) and opt in (
            "timestep",
            "kp",
            "max_tension",
            "disk_mass",
            "disk_radius",
            "bending_stiffness",
            "disk_thickness",
            "armature",
            "damping",
        ):
            hit("B13")  # (fixed) float(value) without the option's name
            return
        assert_names(err, opt)
    else:
        assert xml.startswith("<mujoco")
        if opt not in ("disks_per_segment", "actuation"):  # accepted: a valid number, or m of them
            if opt in ("disk_radius", "damping") and v is None:
                return
            items = list(v) if isinstance(v, (list, tuple)) or (isinstance(v, np.ndarray) and v.ndim) else [v]
            assert len(items) in (1, robot.n_segments) and all(_real_number(x) for x in items), (opt, v)
            zero_ok = opt in ("bending_stiffness", "armature", "damping")
            assert all(math.isfinite(float(x)) and (float(x) > 0 or (zero_ok and float(x) == 0)) for x in items), (
                opt,
                v,
            )


@fuzz(100)
@given(data=st.data())
def test_sweep(data):
    case("sweep")
    params = data.draw(
        st.one_of(st.lists(st.integers(0, 5), max_size=5), st.sampled_from([None, 3, "ab"])), label="params"
    )
    chunk = data.draw(st.one_of(st.integers(-1, 3), st.sampled_from([True, 1.5, "2", None])), label="chunksize")
    out, err = attempt(tdcr.sweep, lambda p: p, params, None, chunk, False)
    if err is not None:
        assert names(err, "chunksize") or not isinstance(params, list) or chunk is not None
        return
    assert out == list(params)
