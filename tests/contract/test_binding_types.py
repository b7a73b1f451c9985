"""Argument types at the compiled binding: every wrongly typed argument of a public entry point
is a TypeError whose message itself (not only a note) starts with the argument's name; bools
are refused wherever a number is expected; the numeric types the Python layer accepts are
accepted here too; and the signatures Python shows are the defaults the calls use."""

from __future__ import annotations

import ast
import inspect
import math
import pathlib
from fractions import Fraction

import numpy as np
import pytest

import tdcr

ROBOT = tdcr.Robot.uniform(2, 0.1, 0.008)
DISK_ROBOT = tdcr.Robot.uniform(2, 0.1, 0.008, disks=5)
Q = np.array([5.0, 0.3, 4.0, 1.0])
# base-referenced lengths of Q, fed to the methods that take tendon lengths
LENGTHS = ROBOT.tendon_lengths(Q, "base")
TIP = [0.0, 0.0, 0.15]

SEG = dict(length=0.1, tendon_radius=0.008)


def seg(**kw):
    return tdcr.Segment(**{**SEG, **kw})


def uniform(**kw):
    return tdcr.Robot.uniform(**{"n_segments": 2, **SEG, **kw})


# Wrong-typed values per kind of argument (bools are wrong for every number and array).
REAL_JUNK = ["a", True, False, np.True_, 1j, b"1", [0.1], (0.1,), np.array([0.1]), object()]
REAL_OPT_JUNK = REAL_JUNK  # None is the default of these, so it is no junk
INT_JUNK = [1.5, 2.0, True, np.True_, "3", [2], 1j]
STR_JUNK = [3, 1.0, True, b"hybrid", ["hybrid"]]
ARRAY_JUNK = ["abc", np.ones(4, bool), [True, False, True, False], np.ones(4, complex), [1j] * 4]
LENGTHS_JUNK = ["abc", np.ones(6, bool), [True] * 6, np.ones(6, complex)]


def _rows(arg, call, values):
    return [pytest.param(arg, call, v, id=f"{call.__name__}-{arg}-{type(v).__name__}{i}") for i, v in enumerate(values)]


def _named(name):
    def deco(f):
        f.__name__ = name
        return f

    return deco


# (argument name, callable of the wrong value, wrong values)
TABLE = []
for _arg in ("length", "tendon_radius"):
    TABLE += _rows(_arg, _named("Segment")(lambda v, a=_arg: seg(**{a: v})), REAL_JUNK)
    TABLE += _rows(_arg, _named("uniform")(lambda v, a=_arg: uniform(**{a: v})), REAL_JUNK)
for _arg in ("radius", "max_curvature"):
    TABLE += _rows(_arg, _named("Segment")(lambda v, a=_arg: seg(**{a: v})), REAL_OPT_JUNK)
    TABLE += _rows(_arg, _named("uniform")(lambda v, a=_arg: uniform(**{a: v})), REAL_OPT_JUNK)
TABLE += _rows("disks", _named("Segment")(lambda v: seg(disks=v)), INT_JUNK)
TABLE += _rows(
    "tendon_angles",
    _named("Segment")(lambda v: seg(tendon_angles=v)),
    ["abc", np.ones(3, bool), [True, False, True], np.ones(3, complex)],
)
TABLE += _rows(
    "stroke",
    _named("Segment")(lambda v: seg(stroke=v)),
    ["ab", 0.1, True, ("a", 0.1), (True, 0.1), (np.True_, 0.1), (1j, 0.1)],
)
TABLE += _rows("n_segments", _named("uniform")(lambda v: uniform(n_segments=v)), INT_JUNK)
TABLE += _rows("convention", _named("Robot")(lambda v: tdcr.Robot(ROBOT.segments, v)), STR_JUNK)
TABLE += _rows("convention", _named("uniform")(lambda v: uniform(convention=v)), STR_JUNK)
TABLE += _rows("segments", _named("Robot")(lambda v: tdcr.Robot(v)), [3, None, ["a"]])

Q_METHODS = {
    "forward": lambda q, **k: ROBOT.forward(q, **k),
    "backbone": lambda q, **k: ROBOT.backbone(q, **k),
    "frame_at": lambda q, **k: ROBOT.frame_at(q, **{"s": 0.05, **k}),
    "disk_frames": lambda q, **k: DISK_ROBOT.disk_frames(q, **k),
    "jacobian": lambda q, **k: ROBOT.jacobian(q, **k),
    "tendon_lengths": lambda q, **k: ROBOT.tendon_lengths(q, **k),
    "tendon_length_jacobian": lambda q, **k: ROBOT.tendon_length_jacobian(q, **k),
    "manipulability": lambda q, **k: tdcr.manipulability(ROBOT, q, **k),
    "dcm_step": lambda q, **k: tdcr.dcm_step(ROBOT, q, [0.01, 0.0, 0.0], **k),
}
L_METHODS = {
    "configuration": lambda x, **k: ROBOT.configuration(x, **k),
    "actuation_jacobian": lambda x, **k: ROBOT.actuation_jacobian(x, **{"coordinates": "curvature", **k}),
    "tendon_jacobian": lambda x, **k: ROBOT.tendon_jacobian(x, **k),
}
for _name, _f in Q_METHODS.items():
    TABLE += _rows("q", _named(_name)(lambda v, f=_f: f(v)), ARRAY_JUNK)
    if _name != "dcm_step":
        TABLE += _rows("coordinates", _named(_name)(lambda v, f=_f: f(Q, coordinates=v)), STR_JUNK)
for _name, _f in L_METHODS.items():
    TABLE += _rows("lengths", _named(_name)(lambda v, f=_f: f(v)), LENGTHS_JUNK)
    TABLE += _rows("reference", _named(_name)(lambda v, f=_f: f(LENGTHS, reference=v)), STR_JUNK)
    TABLE += _rows("tolerance", _named(_name)(lambda v, f=_f: f(LENGTHS, tolerance=v)), REAL_JUNK + [None])
TABLE += _rows("coordinates", _named("configuration")(lambda v: ROBOT.configuration(LENGTHS, coordinates=v)), STR_JUNK)
for _name in ("tendon_lengths", "tendon_length_jacobian"):
    TABLE += _rows("reference", _named(_name)(lambda v, n=_name: getattr(ROBOT, n)(Q, reference=v)), STR_JUNK)
TABLE += _rows(
    "out", _named("forward")(lambda v: ROBOT.forward(Q, out=v)), ["a", np.zeros((3, 4, 4), np.float32), [[0.0] * 4] * 4]
)
TABLE += _rows("out", _named("jacobian")(lambda v: ROBOT.jacobian(Q, out=v)), ["a", np.zeros((6, 4), int), True])
TABLE += _rows("points_per_segment", _named("backbone")(lambda v: ROBOT.backbone(Q, v)), INT_JUNK)
TABLE += _rows("disks_per_segment", _named("disk_frames")(lambda v: DISK_ROBOT.disk_frames(Q, v)), INT_JUNK)
TABLE += _rows("s", _named("frame_at")(lambda v: ROBOT.frame_at(Q, v)), REAL_JUNK + [None])
for _name, _f in (
    ("jacobian", lambda **k: ROBOT.jacobian(Q, **k)),
    ("tendon_jacobian", lambda **k: ROBOT.tendon_jacobian(LENGTHS, **k)),
):
    TABLE += _rows("s", _named(_name)(lambda v, f=_f: f(s=v)), REAL_OPT_JUNK)
    TABLE += _rows("point", _named(_name)(lambda v, f=_f: f(point=v)), INT_JUNK)
    TABLE += _rows("kind", _named(_name)(lambda v, f=_f: f(kind=v)), STR_JUNK)
for _name, _f in (("to_curvature", tdcr.to_curvature), ("to_kappa_phi", tdcr.to_kappa_phi)):
    TABLE += _rows("q", _named(_name)(lambda v, f=_f: f(v)), ARRAY_JUNK)
TABLE += _rows("kind", _named("manipulability")(lambda v: tdcr.manipulability(ROBOT, Q, kind=v)), STR_JUNK)
# Python-layer entry points that pass an argument straight to the core
TABLE += _rows("tol", _named("inverse_kinematics")(lambda v: ROBOT.inverse_kinematics(TIP, tol=v)), REAL_JUNK)
TABLE += _rows("task", _named("inverse_kinematics")(lambda v: ROBOT.inverse_kinematics(TIP, task=v)), STR_JUNK)
TABLE += _rows(
    "coordinates", _named("inverse_kinematics")(lambda v: ROBOT.inverse_kinematics(TIP, coordinates=v)), STR_JUNK
)
TABLE += _rows("target", _named("inverse_kinematics")(lambda v: ROBOT.inverse_kinematics(v)), ["abc", [True] * 3])
TABLE += _rows("samples", _named("workspace")(lambda v: tdcr.workspace(ROBOT, v)), INT_JUNK)
TABLE += _rows("damping", _named("dcm_step")(lambda v: tdcr.dcm_step(ROBOT, Q, [0.01, 0, 0], damping=v)), REAL_JUNK)
for _arg in ("task", "method", "coordinates"):
    TABLE += _rows(
        _arg, _named("dcm_step")(lambda v, a=_arg: tdcr.dcm_step(ROBOT, Q, [0.01, 0, 0], **{a: v})), STR_JUNK
    )
TABLE += _rows("tip_velocity", _named("dcm_step")(lambda v: tdcr.dcm_step(ROBOT, Q, v)), ["abc", [True] * 3])


@pytest.mark.parametrize("arg, call, value", TABLE)
def test_wrong_type_is_a_type_error_naming_the_argument(arg, call, value):
    with pytest.raises(TypeError) as info:
        call(value)
    msg = str(info.value)
    assert msg.startswith(f"{arg}:") or msg.startswith(f"{arg}["), msg


BOOL_ROWS = [
    p
    for p in TABLE
    if isinstance(p.values[2], (bool, np.bool_))
    or (isinstance(p.values[2], np.ndarray) and p.values[2].dtype == bool)
    or (isinstance(p.values[2], (list, tuple)) and any(isinstance(x, (bool, np.bool_)) for x in p.values[2]))
]


def test_the_table_covers_bools_for_every_numeric_argument():
    """Bools (Python, numpy, bool arrays and lists of bools) are in the table for each number
    or array argument: the compiled core used to take them as 1.0 and 0.0."""
    args = {p.values[0] for p in BOOL_ROWS}
    for a in (
        "length",
        "tendon_radius",
        "radius",
        "max_curvature",
        "stroke",
        "tendon_angles",
        "q",
        "lengths",
        "s",
        "tolerance",
        "disks",
        "point",
        "n_segments",
        "points_per_segment",
        "disks_per_segment",
    ):
        assert a in args, a


@pytest.mark.parametrize(
    "value",
    [
        0.1,
        1,
        np.float64(0.1),
        np.float32(0.1),
        np.int64(1),
        np.array(0.1),
        np.array(1, dtype=np.int32),
        Fraction(1, 10),
    ],
)
def test_every_real_number_type_the_python_layer_takes_is_taken(value):
    s = seg(length=value, radius=value)
    assert s.length == pytest.approx(float(value), rel=1e-7) and s.radius == s.length
    assert ROBOT.frame_at(Q, value * 0.1).shape == (4, 4)
    np.testing.assert_array_equal(
        ROBOT.configuration(LENGTHS, tolerance=value), ROBOT.configuration(LENGTHS, tolerance=float(value))
    )


def test_stroke_takes_any_pair_and_refuses_other_lengths():
    for pair in [(-0.01, 0.01), [-0.01, 0.01], np.array([-0.01, 0.01])]:
        assert seg(stroke=pair).stroke == (-0.01, 0.01)
    for bad in [(-0.01,), (-0.01, 0.0, 0.01), ()]:
        with pytest.raises(tdcr.ShapeError, match=r"^stroke: expected shape"):
            seg(stroke=bad)


def test_unknown_option_names_the_argument_and_the_choices():
    with pytest.raises(tdcr.TdcrError, match=r"^kind: unknown value \"world\".*'hybrid'"):
        ROBOT.jacobian(Q, kind="world")
    with pytest.raises(TypeError, match=r"^kind: expected a str, one of 'spatial', 'body', 'hybrid'; got int 3"):
        ROBOT.jacobian(Q, kind=3)


# --- The signatures Python shows are the defaults the calls use --------------------------------

STUB = ast.parse((pathlib.Path(tdcr.__file__).parent / "_core.pyi").read_text())


def _stub_defaults(cls: str, method: str) -> dict:
    for node in STUB.body:
        if isinstance(node, ast.ClassDef) and node.name == cls:
            for f in node.body:
                if isinstance(f, ast.FunctionDef) and f.name == method:
                    a = f.args
                    pos = a.posonlyargs + a.args
                    out = {p.arg: d for p, d in zip(pos[len(pos) - len(a.defaults) :], a.defaults)}
                    out.update({p.arg: d for p, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None})
                    return {k: (v.value if isinstance(v, ast.Constant) else ...) for k, v in out.items()}
    raise AssertionError(f"{cls}.{method} not in the stub")


METHODS = [
    "forward",
    "backbone",
    "frame_at",
    "disk_frames",
    "jacobian",
    "tendon_lengths",
    "tendon_length_jacobian",
    "configuration",
    "actuation_jacobian",
    "tendon_jacobian",
    "uniform",
]


@pytest.mark.parametrize("method", METHODS + ["__new__"])
def test_runtime_signature_matches_the_stub(method):
    """Parameter names, kinds and literal defaults of the runtime signature (spelled out in
    the binding's text_signature) agree with _core.pyi."""
    # the constructor is pyo3's __new__; its signature is the class's
    runtime = inspect.signature(getattr(tdcr._core.Robot, method) if method != "__new__" else tdcr._core.Robot)
    stub = _stub_defaults("Robot", method)
    rt = {n: p.default for n, p in runtime.parameters.items() if p.default is not inspect.Parameter.empty}
    assert set(rt) == set(stub), (rt, stub)
    for name, d in stub.items():
        if d is not ...:
            assert rt[name] == d, (method, name, rt[name], d)
    assert rt.get("tolerance", tdcr.DEFAULT_TOLERANCE) == tdcr.DEFAULT_TOLERANCE


def _call(method, **kw):
    if method in ("configuration", "actuation_jacobian", "tendon_jacobian"):
        x = LENGTHS
        if method == "actuation_jacobian":
            kw.setdefault("coordinates", "curvature")
    else:
        x = Q
    robot = DISK_ROBOT if method == "disk_frames" else ROBOT
    if method == "frame_at":
        return robot.frame_at(x, 0.05, **kw)
    return getattr(robot, method)(x, **kw)


OTHER = {"coordinates": "curvature", "kind": "spatial", "reference": "segment"}


@pytest.mark.parametrize("method", METHODS[:-1])
def test_shown_defaults_are_the_defaults_used(method):
    """Passing each option at the default the signature shows gives the result of omitting
    it, and another value gives another result (so the check can fail)."""
    params = inspect.signature(getattr(tdcr._core.Robot, method)).parameters
    for name, other in OTHER.items():
        if name not in params or (method == "actuation_jacobian" and name == "coordinates"):
            continue
        shown = params[name].default
        np.testing.assert_array_equal(_call(method, **{name: shown}), _call(method))
        assert _outcome(method, **{name: other}) != _outcome(method), (method, name)


def _outcome(method, **kw):
    """The result as bytes, or the exception type (base lengths read as segment-referenced
    ones are infeasible)."""
    try:
        return _call(method, **kw).tobytes()
    except ValueError as exc:
        return type(exc)


def test_tendon_length_default_reference_is_base():
    """The package's one default: base-referenced lengths, what motors and MuJoCo see."""
    for method in ("tendon_lengths", "tendon_length_jacobian"):
        assert inspect.signature(getattr(tdcr.Robot, method)).parameters["reference"].default == "base"
    for method in ("configuration", "actuation_jacobian", "tendon_jacobian"):
        assert inspect.signature(getattr(tdcr.Robot, method)).parameters["reference"].default == "base"
    np.testing.assert_allclose(ROBOT.configuration(ROBOT.tendon_lengths(Q)), Q, rtol=1e-9)
    assert not np.allclose(ROBOT.tendon_lengths(Q), ROBOT.tendon_lengths(Q, "segment"))
    assert math.isclose(tdcr.DEFAULT_TOLERANCE, 1e-6)
