"""The topology steps of :func:`tdcr.mujoco.from_model`: which tendons are read, their sites,
the base body and the serial chain of bodies that carries them.

Every step raises a ValueError naming what it found and why it breaks the reading (see the
module docstring of :mod:`tdcr.mujoco.model_map`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .._validate import integer

__all__ = ["Reader", "TendonPaths", "backbone_path", "base_and_chain", "tendon_paths"]


@dataclass(frozen=True)
class Reader:
    """The model being read, with the names used in messages."""

    mj: Any
    model: Any
    tol: float

    def body(self, i: int) -> str:
        return _name(self.mj, self.model, self.mj.mjtObj.mjOBJ_BODY, i, "body")

    def tendon(self, i: int) -> str:
        return _name(self.mj, self.model, self.mj.mjtObj.mjOBJ_TENDON, i, "tendon")

    def resolve(self, value: Any, kind: Any, what: str, count: int) -> int:
        """A MuJoCo id from an id or a name (ValueError naming ``what``)."""
        if isinstance(value, str):
            i = self.mj.mj_name2id(self.model, kind, value)
            if i < 0:
                noun = what.split("[")[0].rstrip("s")
                raise ValueError(f"{what}: the model has no {noun} named {value!r}")
            return int(i)
        i = integer(what, value, ge=0)
        if i >= count:
            raise ValueError(f"{what}: id {i} out of range (the model has {count})")
        return i


@dataclass(frozen=True)
class TendonPaths:
    """The tendons read: their ids, each one's hole sites and their bodies (termination sites
    cut off), and the cut termination sites."""

    ids: List[int]
    paths: Dict[int, List[int]]
    bodies: Dict[int, List[int]]
    terminations: Dict[int, List[int]]


def _name(mj: Any, model: Any, obj: Any, i: int, what: str) -> str:
    n = mj.mj_id2name(model, obj, int(i))
    return f"{what} {int(i)}" + (f" ({n!r})" if n else "")


def _select(r: Reader, tendons: Optional[Sequence[Any]]) -> List[int]:
    """The tendon ids to read: the given ones, or every spatial tendon through sites."""
    model, site_wrap = r.model, int(r.mj.mjtWrap.mjWRAP_SITE)
    if tendons is None:  # the spatial tendons through sites (fixed tendons wrap joints)
        ids = [
            t
            for t in range(model.ntendon)
            if int(model.tendon_num[t]) > 0 and int(model.wrap_type[int(model.tendon_adr[t])]) == site_wrap
        ]
    else:
        if isinstance(tendons, (str, bytes)):
            tendons = [tendons]
        obj = r.mj.mjtObj.mjOBJ_TENDON
        ids = [r.resolve(t, obj, f"tendons[{k}]", model.ntendon) for k, t in enumerate(tendons)]
        if len(set(ids)) != len(ids):
            raise ValueError(f"tendons: a tendon is given twice ({ids})")
    if len(ids) < 3:
        raise ValueError(f"model: found {len(ids)} spatial tendon(s); a TDCR segment needs at least 3 tendons")
    return ids


def tendon_paths(r: Reader, tendons: Optional[Sequence[Any]]) -> TendonPaths:
    """The tendons read and their sites. A termination site, a tendon's last sites on the body
    of its last hole (e.g. at the far end of the last link), is cut off: the chords between
    them are rigid (one body), so they add a constant length and no wrench, and the tendon is
    read as ending at its last hole."""
    model, site_wrap = r.model, int(r.mj.mjtWrap.mjWRAP_SITE)
    ids = _select(r, tendons)
    paths: Dict[int, List[int]] = {}
    for t in ids:
        adr, num = int(model.tendon_adr[t]), int(model.tendon_num[t])
        if any(int(model.wrap_type[adr + k]) != site_wrap for k in range(num)):
            raise ValueError(
                f"{r.tendon(t)} wraps a geometry or a pulley: only tendons through sites are read as TDCR tendons"
            )
        paths[t] = [int(model.wrap_objid[adr + k]) for k in range(num)]
        if num < 2:
            raise ValueError(
                f"{r.tendon(t)} has {num} site: a TDCR tendon runs from the base through at least one disk"
            )
    bodies = {t: [int(model.site_bodyid[s]) for s in p] for t, p in paths.items()}
    terminations: Dict[int, List[int]] = {}
    for t in ids:
        b = bodies[t]
        k = len(b)
        while k > 2 and b[k - 1] == b[k - 2]:
            k -= 1
        if k < len(b):
            terminations[t] = paths[t][k:]
            paths[t], bodies[t] = paths[t][:k], b[:k]
    return TendonPaths(ids=ids, paths=paths, bodies=bodies, terminations=terminations)


def _rigidly_below(model: Any, a: int, b: int) -> bool:
    """True if body b is a descendant of body a with no joint on b or between them."""
    while b > 0 and b != a:
        if int(model.body_jntnum[b]) > 0:
            return False
        b = int(model.body_parentid[b])
    return b == a


def _is_ancestor(model: Any, a: int, b: int) -> bool:
    """True if body a is b or an ancestor of b."""
    while b > 0:
        if b == a:
            return True
        b = int(model.body_parentid[b])
    return a == b


def _base(r: Reader, tp: TendonPaths, base_body: Any) -> int:
    """The body of the base plane: the first holes' body (fixed to ``base_body`` if given)."""
    bodies = tp.bodies
    if base_body is None:
        firsts = sorted({b[0] for b in bodies.values()})
        if len(firsts) != 1:
            raise ValueError(
                f"model: the tendons start on different bodies "
                f"({', '.join(r.body(b) for b in firsts)}); pass base_body= and "
                f"tendons= to choose one robot"
            )
        return firsts[0]
    base = r.resolve(base_body, r.mj.mjtObj.mjOBJ_BODY, "base_body", r.model.nbody)
    for t, b in bodies.items():
        if b[0] != base and not _rigidly_below(r.model, base, b[0]):
            raise ValueError(
                f"{r.tendon(t)} starts on {r.body(b[0])}, not on the base {r.body(base)} (nor on a "
                f"body fixed to it without joints)"
            )
    return bodies[tp.ids[0]][0]


def _check_prefix(r: Reader, t: int, b: List[int], chain: List[int], longest: int) -> None:
    """ValueError unless tendon t's bodies ``b`` are a prefix of the ``chain``."""
    if len(set(b)) != len(b):
        dup = next(x for x in b if b.count(x) > 1)
        raise ValueError(f"{r.tendon(t)} has two sites on {r.body(dup)}: a TDCR tendon has one hole per disk")
    if b == chain[: len(b)]:
        return
    k = next(k for k in range(len(b)) if k >= len(chain) or b[k] != chain[k])
    if k < len(chain) and b[k] in chain:
        raise ValueError(
            f"{r.tendon(t)} skips {r.body(chain[k])} (goes on to "
            f"{r.body(b[k])}): every tendon needs a hole in every disk up "
            f"to its end"
        )
    raise ValueError(
        f"branching chains: {r.tendon(t)} goes from {r.body(b[k - 1])} to {r.body(b[k])}, "
        f"{r.tendon(longest)} to {r.body(chain[k]) if k < len(chain) else 'nowhere'}: the "
        f"backbone must be one serial chain"
    )


def base_and_chain(r: Reader, tp: TendonPaths, base_body: Any) -> Tuple[int, List[int]]:
    """(base body, the site-plane bodies from the base on): the longest tendon's bodies, along
    a prefix of which every other tendon runs, each a descendant of the one before."""
    base = _base(r, tp, base_body)
    longest = max(tp.ids, key=lambda t: (len(tp.bodies[t]), -t))
    chain = tp.bodies[longest]
    for t in tp.ids:
        _check_prefix(r, t, tp.bodies[t], chain, longest)
    for k in range(1, len(chain)):
        if not _is_ancestor(r.model, chain[k - 1], chain[k]) or chain[k - 1] == chain[k]:
            raise ValueError(
                f"{r.body(chain[k])} is not a descendant of {r.body(chain[k - 1])}: the "
                f"tendon sites must run along a serial chain of bodies"
            )
    return base, chain


def backbone_path(r: Reader, base: int, chain: List[int]) -> List[int]:
    """The bodies from the base to the last site plane's body; ValueError if a body on it has a
    second child whose subtree carries joints (a branching chain)."""
    model = r.model
    path = [chain[-1]]
    while path[-1] != base:
        path.append(int(model.body_parentid[path[-1]]))
    path.reverse()
    on_path = set(path)
    parent = np.asarray(model.body_parentid, dtype=np.int64)
    # bodies are numbered parents first, so one pass finds every subtree that carries a joint
    jointed = np.asarray(model.body_jntnum, dtype=np.int64) > 0
    for b in range(model.nbody - 1, 0, -1):
        jointed[parent[b]] |= jointed[b]
    children: Dict[int, List[int]] = {}
    for c in range(1, model.nbody):
        children.setdefault(int(parent[c]), []).append(c)
    for body in path[:-1]:
        if body == 0:  # a robot on the world body: the rest of the scene is not a branch
            continue
        for c in children.get(body, []):
            if c not in on_path and jointed[c]:
                raise ValueError(
                    f"branching chains: {r.body(body)} has a second child {r.body(c)} "
                    f"with joints besides the backbone: the backbone must be one "
                    f"serial chain"
                )
    return path
