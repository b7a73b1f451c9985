"""Shared helpers of the contract and reliability tests (test_validation, test_out, test_fuzz,
test_regressions, test_edge_cases, test_threads, test_memory, test_mujoco_faults): the one
helper set for "errors name the argument", "inputs are never mutated" and "layouts agree";
not a test module.

* ``attempt`` runs a call and classifies it: a result, or ValueError/TypeError. Anything else
  (pyo3 ``PanicException``, ``RuntimeError("internal error …")``, ``OverflowError``,
  ``MemoryError``, ``AttributeError`` …) fails the test immediately.
* ``names``/``assert_names``/``raises_naming``: the message (with PEP 678 notes, where pyo3
  writes "while processing 'x'") names the argument.
* ``snapshot``/``unchanged``: an input is the same after the call; ``layouts``: the same values
  as every other array-like that must give the same result.
* ``known_*`` / ``hit``: the known-bug regions of ``docs/reliability.md`` ("Known bugs"). A
  property test asks ``known_*`` only *after* a property failed, to decide whether the failure
  is one of the documented bugs (counted in ``KNOWN_HITS`` and reported) or a new one (the
  test fails). Only bugs in ``OPEN_BUGS`` are tolerated: each open bug also has a
  strict-xfail reproducer, so a fix shows up as an XPASS; then remove its marker and its id
  from ``OPEN_BUGS``, and the fuzz tests treat any recurrence as a regression.
"""

from __future__ import annotations

import collections
import contextlib
import math
import re
from typing import Any, Callable, Iterator, Optional, Tuple

import numpy as np
import pytest

ALLOWED = (ValueError, TypeError)

#: generated cases per test and API calls made by them (reported by test_fuzz).
CASES: collections.Counter = collections.Counter()
CALLS: collections.Counter = collections.Counter()
#: failures recognised as a documented known bug, by bug id.
KNOWN_HITS: collections.Counter = collections.Counter()


class Unexpected(AssertionError):
    """An exception other than ValueError/TypeError escaped the API."""


def attempt(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Tuple[Any, Optional[BaseException]]:
    """(result, None) or (None, the ValueError/TypeError). Any other exception, including
    pyo3's PanicException (a BaseException), raises ``Unexpected``."""
    CALLS[getattr(fn, "__name__", "call")] += 1
    try:
        return fn(*args, **kwargs), None
    except ALLOWED as exc:
        return None, exc
    except (KeyboardInterrupt, SystemExit):  # pragma: no cover
        raise
    except BaseException as exc:
        raise Unexpected(
            f"{type(exc).__module__}.{type(exc).__qualname__} escaped "
            f"{getattr(fn, '__qualname__', fn)!s} (only ValueError/TypeError are allowed): {exc}"
        ) from exc


def message(exc: BaseException) -> str:
    return "\n".join([str(exc), *getattr(exc, "__notes__", [])])


def names(exc: BaseException, *args: str) -> bool:
    """Whether the message names one of ``args`` as the argument at fault: "arg: …" (also
    "arg[3]: …" and "point, s: …"), or pyo3's "argument 'arg'" / "while processing 'arg'".
    A bare mention (e.g. numpy's "could not convert string to float: 'a'") does not count."""
    msg = message(exc)
    for a in args:
        e = re.escape(a)
        if re.search(rf"(^|[\s,(])({e})(\[\d+\])?(, [A-Za-z_]+)*\s*:", msg, re.M):
            return True
        if re.search(rf"(argument|processing) '{e}'", msg):
            return True
    return False


def assert_names(exc: BaseException, *args: str) -> None:
    assert names(exc, *args), f"{type(exc).__name__} names none of {args}: {message(exc)}"


@contextlib.contextmanager
def raises_naming(arg: str, *extra: str, exc: Any = ALLOWED) -> Iterator[Any]:
    """``pytest.raises(exc)`` whose exception also names ``arg`` as the argument at fault
    (:func:`names`) and whose message (with PEP 678 notes) contains each of ``extra``."""
    with pytest.raises(exc) as info:
        yield info
    assert_names(info.value, arg)
    for e in extra:
        assert e in message(info.value), f"{e!r} not in: {message(info.value)}"


def all_finite(*arrays: Any) -> bool:
    return all(bool(np.all(np.isfinite(np.asarray(a, dtype=float)))) for a in arrays)


def snapshot(x: Any) -> Any:
    """A deep copy to compare an input with after a call."""
    if isinstance(x, np.ndarray):
        return x.copy()
    if isinstance(x, (list, tuple)):
        return type(x)(snapshot(v) for v in x)
    return x


def unchanged(x: Any, before: Any) -> bool:
    if isinstance(x, np.ndarray):
        return (
            x.dtype == before.dtype
            and x.shape == before.shape
            and bool(np.array_equal(x, before, equal_nan=x.dtype.kind in "fc"))
        )
    if isinstance(x, (list, tuple)):
        return type(x) is type(before) and len(x) == len(before) and all(unchanged(a, b) for a, b in zip(x, before))
    if isinstance(x, float) and math.isnan(x):
        return isinstance(before, float) and math.isnan(before)
    return x == before


def layouts(x: np.ndarray) -> dict:
    """The values of a float64 array as other array-likes that must give the same result:
    list, tuple, Fortran order, strided and reversed views, read-only, big-endian, object
    dtype, and float32 / int arrays when those hold the values exactly."""
    out = {"list": x.tolist(), "tuple": _tuples(x.tolist())}
    big = np.zeros(x.shape[:-1] + (2 * x.shape[-1],)) if x.ndim else np.zeros(2)
    if x.ndim:
        big[..., ::2] = x
        out["strided"] = big[..., ::2]
        rev = np.ascontiguousarray(x[..., ::-1])
        out["reversed_view"] = rev[..., ::-1]
    out["fortran"] = np.asfortranarray(x)
    if x.ndim == 2:
        out["transposed_view"] = np.ascontiguousarray(x.T).T
    ro = x.copy()
    ro.setflags(write=False)
    out["readonly"] = ro
    out["big_endian"] = x.astype(">f8")
    out["object"] = x.astype(object)
    with np.errstate(over="ignore", invalid="ignore"):
        f32 = x.astype(np.float32)
        if np.array_equal(f32.astype(np.float64), x):
            out["float32"] = f32
        if np.all(np.abs(x) < 2.0**62) and np.array_equal(np.round(x), x):
            out["int64"] = x.astype(np.int64)
    return out


def _tuples(v: Any) -> Any:
    return tuple(_tuples(i) for i in v) if isinstance(v, list) else v


# ---------------------------------------------------------------------------------------------
# Known bugs (docs/reliability.md, "Known bugs"): predicates on the inputs
# ---------------------------------------------------------------------------------------------
#: t = κ·ℓ is subnormal: sinc(t/2) is computed as sin(t/2)/(t/2) with t/2 → 0, 0/0 = NaN (B1).
SUBNORMAL_T = 4 * 2.2250738585072014e-308
#: κ·ℓ (or κ·s of an interior point) overflows: sin/cos(inf) = NaN (B2).
HUGE_T = 1e306


def _kappas(robot: Any, q: np.ndarray, coordinates: str) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64).reshape(-1, robot.n_config)
    with np.errstate(over="ignore"):
        if coordinates == "curvature":
            return np.hypot(q[:, 0::2], q[:, 1::2])
        return np.abs(q[:, 0::2])


def pieces_at(robot: Any, s: Optional[float] = None, points_per_segment: Optional[int] = None) -> np.ndarray:
    """The shortest arc a call evaluates in each segment: the part of the segment up to
    arc length ``s`` (frame_at, jacobian(s=…)), or ℓ/points_per_segment (backbone)."""
    lengths = np.array([seg.length for seg in robot.segments])
    out = lengths.copy()
    if points_per_segment:
        out = lengths / points_per_segment
    if s is not None:
        start = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
        inside = (s > start) & (s <= start + lengths)
        out = np.where(inside, s - start, out)
    return out


def known_nan_region(
    robot: Any,
    q: Any,
    coordinates: str = "kappa_phi",
    *,
    paper_curvature_derivative: bool = False,
    pieces: Optional[np.ndarray] = None,
) -> Optional[str]:
    """The known bug whose region (robot, q) lies in, or None.

    B1: a segment (or the evaluated piece of it, ``pieces``) with a subnormal bend angle
    0 < |κ|·ℓ. B2: |κ|·ℓ > 1e306 (overflow of t; in curvature coordinates also of
    hypot(κx, κy)). B3: a paper-convention robot differentiated in curvature coordinates at
    0 < κ < 1e-290 (the paper frame's ∂/∂κx carries 1/κ, which overflows)."""
    try:
        k = _kappas(robot, q, coordinates)
    except (ValueError, TypeError):
        return None
    lengths = np.array([seg.length for seg in robot.segments])
    with np.errstate(over="ignore", invalid="ignore"):
        t = k * lengths
        tp = k * (lengths if pieces is None else pieces)
    if np.any(~np.isfinite(t)) or np.any(t > HUGE_T):
        return "B2"
    if np.any((t > 0) & (t < SUBNORMAL_T)) or np.any((tp > 0) & (tp < SUBNORMAL_T)):
        return "B1"
    if paper_curvature_derivative and robot.convention == "paper" and np.any((k > 0) & (k < 1e-290)):
        return "B3"
    return None


def known_conversion_overflow(q: Any) -> Optional[str]:
    """B5: to_kappa_phi returns κ = hypot(κx, κy) = inf when it exceeds the float range."""
    q = np.asarray(q, dtype=np.float64)
    with np.errstate(over="ignore"):
        h = np.hypot(q[..., 0::2], q[..., 1::2])
    return "B5" if np.any(~np.isfinite(h)) else None


#: the known bugs still open (docs/reliability.md); a fixed one is removed from this set, and
#: any later occurrence of it then fails the fuzz tests as a regression.
OPEN_BUGS: set = set()  # every known bug is fixed; add an id here while one is open


def hit(bug: str) -> bool:
    assert bug in OPEN_BUGS, f"known bug {bug} is marked fixed (not in OPEN_BUGS) but occurred again"
    KNOWN_HITS[bug] += 1
    return True


def finite_or_known(out: Any, bug: Optional[str], what: str) -> None:
    """Asserts the arrays are finite, unless the inputs lie in a known bug's region."""
    outs = out if isinstance(out, tuple) else (out,)
    if all_finite(*outs):
        return
    if bug is not None:
        hit(bug)
        return
    raise AssertionError(f"{what}: non-finite result for finite input: {outs}")
