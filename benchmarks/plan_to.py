"""Goal-directed planning benchmark (tdcr.plan_to) against OMPL's RRTConnect driven from
Python through tdcr's own checks, with the time of each broken down.

* **Scenes**: ``tdcr.scenarios.goal_scenes(n, seed)`` (feasible by construction: a hidden
  start → via → goal motion keeps ≥ 8 mm of clearance; one obstacle blocks the straight tip
  line or the straight C-space motion; m = 3, 4, 5; position, pose and configuration goals)
  and ``goal_scenes(n, seed, hard=True)`` (up to four blocking spheres and a corridor of
  6–10 spheres around the reference motion).
* **The same goal configuration for both.** For a tip goal, tdcr's IK (from random starts,
  the first collision-free solution) gives one goal configuration G per scene, timed apart
  ("ik"). **Search only**: ``plan_to`` and OMPL both plan q0 → G (a configuration goal, no
  IK inside either). **Whole query**: ``plan_to`` on the scene's own goal (its IK inside)
  against OMPL's search plus the time of G's IK.
* **tdcr**: ``time_limit=5``, seed i. Its time is ``planning_time`` (the core's wall time:
  goal IK, search, shortcuts), broken into those phases, the time inside the edge
  certificates, and the counts of state and motion checks.
* **OMPL** (the ``ompl`` PyPI package): ``og.RRTConnect`` on the 2m-dimensional box of the
  curvature limits, with ``tdcr._core._GoalChecks.state`` / ``.motion`` as its state
  validity checker and motion validator (the very checks of plan_to: the exact clearance >
  margin, the certified edge), no simplification; success is an exact solution within 5 s.
  Its time is setup + solve, broken into the time inside tdcr's check calls, the rest of
  the Python callbacks (state → numpy conversion), and OMPL itself (the remainder); its
  ``PathSimplifier.ropeShortcutPath`` on the solution is timed apart ("shortcut").
* Times are wall times on a shared machine, medians over the scenes; "ratio" is the median of
  per-scene OMPL/tdcr ratios on scenes both solve.

    python benchmarks/plan_to.py [--scenes 12] [--hard 12] [--seed 0]
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from tdcr import _core
from tdcr.goal import _options
from tdcr.planning import _obstacle_tuple
from tdcr.scenarios import GoalScene, goal_scenes

LIMIT = 5.0
THRESHOLDS = (0.1, 1.0, 5.0)


def _obs(scene: GoalScene) -> list:
    return [_obstacle_tuple(i, o) for i, o in enumerate(scene.obstacles)]


def goal_config(scene: GoalScene, checks: Any) -> Tuple[Optional[np.ndarray], float]:
    """A valid goal configuration (the goal itself, or tdcr's IK from random starts) and the
    time (s) it took."""
    t0 = time.perf_counter()
    g = np.asarray(scene.goal)
    if g.shape == (scene.robot.n_config,):
        return g, time.perf_counter() - t0
    task = "pose" if g.shape == (4, 4) else "position"
    for seed in range(24):
        r = scene.robot.inverse_kinematics(g, task=task, tol=2.5e-4, seed=seed, coordinates="curvature", restarts=2)
        if r.converged and checks.state(r.q):
            return np.asarray(r.q), time.perf_counter() - t0
    return None, time.perf_counter() - t0


def tdcr_plan(scene: GoalScene, goal: np.ndarray, seed: int) -> Dict[str, Any]:
    """plan_to's core on (q0 → goal): success, planning time and its breakdown (s)."""
    kw = _options(time_limit=LIMIT, seed=seed)
    d = _core._plan_to(scene.robot, np.asarray(scene.q0), np.asarray(goal), _obs(scene), kw)
    ik, search, shortcut, _ = d["phase_time"]
    return {
        "success": bool(d["success"]),
        "time": float(d["planning_time"]),
        "ik": ik,
        "search": search,
        "shortcut": shortcut,
        "certify": float(d["certify_time"]),
        "states": int(d["state_checks"]),
        "motions": int(d["motion_checks"]),
    }


def ompl_plan(scene: GoalScene, goal: np.ndarray, checks: Any, limit: float = LIMIT) -> Dict[str, Any]:
    """OMPL RRTConnect q0 → goal through tdcr's checks: success, time and its breakdown (s)."""
    from ompl import base as ob
    from ompl import geometric as og

    t0 = time.perf_counter()
    robot = scene.robot
    n = robot.n_config
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for j, s in enumerate(robot.segments):
        lim = s.curvature_limit()
        for c in (2 * j, 2 * j + 1):
            bounds.setLow(c, -lim)
            bounds.setHigh(c, lim)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    acc = {"states": 0, "motions": 0, "inside": 0.0, "callbacks": 0.0}

    def vec(st: Any) -> np.ndarray:
        return np.array([st[i] for i in range(n)])

    def state_ok(st: Any) -> bool:
        c0 = time.perf_counter()
        q = vec(st)
        c1 = time.perf_counter()
        ok = bool(checks.state(q))
        c2 = time.perf_counter()
        acc["states"] += 1
        acc["inside"] += c2 - c1
        acc["callbacks"] += c2 - c0
        return ok

    si.setStateValidityChecker(state_ok)

    class Certified(ob.MotionValidator):
        def checkMotion(self, a: Any, b: Any, *rest: Any) -> bool:
            c0 = time.perf_counter()
            qa, qb = vec(a), vec(b)
            c1 = time.perf_counter()
            ok = bool(checks.motion(qa, qb))
            c2 = time.perf_counter()
            acc["motions"] += 1
            acc["inside"] += c2 - c1
            acc["callbacks"] += c2 - c0
            return ok

    mv = Certified(si)
    si.setMotionValidator(mv)
    si.setup()
    start, end = space.allocState(), space.allocState()
    for i in range(n):
        start[i], end[i] = float(scene.q0[i]), float(goal[i])
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, end)
    planner = og.RRTConnect(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    setup = time.perf_counter() - t0
    status = planner.solve(max(0.0, limit - setup))
    total = time.perf_counter() - t0
    ok = bool(status) and pdef.hasExactSolution()
    searched = dict(acc)
    simplify = 0.0
    if ok:  # OMPL's shortcutting, to compare with plan_to's (not part of "time")
        path = pdef.getSolutionPath()
        c0 = time.perf_counter()
        og.PathSimplifier(si).ropeShortcutPath(path)
        simplify = time.perf_counter() - c0
    return {"success": ok, "time": total, "setup": setup, "simplify": simplify, **searched}


def _median(rows: List[Dict[str, Any]], key: str) -> float:
    return statistics.median(r[key] for r in rows)


def _success(rows: List[Dict[str, Any]], key: str = "time") -> Dict[str, float]:
    return {f"ok≤{x:g}s": sum(r["success"] and r[key] <= x for r in rows) / len(rows) for x in THRESHOLDS}


def _times(rows: List[Dict[str, Any]]) -> Dict[str, float]:
    """Median and p95 wall time (ms) of ``rows``, and their success within each threshold."""
    t = [r["time"] for r in rows]
    return {"median_ms": 1e3 * statistics.median(t), "p95_ms": 1e3 * float(np.percentile(t, 95)), **_success(rows)}


def _ratio(ours: List[Dict[str, Any]], theirs: List[Dict[str, Any]], a: str, b: str) -> float:
    both = [t[b] / o[a] for o, t in zip(ours, theirs) if o["success"] and t["success"] and o[a] > 0]
    return statistics.median(both) if both else float("nan")


def run_group(scenes: List[GoalScene], seed: int, peer: bool) -> Dict[str, Dict[str, Any]]:
    """Both planners on the same scenes: whole-query and search-only rows."""
    full, same, theirs, iks = [], [], [], []
    no_goal, found = 0, []
    for i, s in enumerate(scenes):
        checks = _core._GoalChecks(s.robot, _obs(s), _core.GOAL_MARGIN)
        g, t_ik = goal_config(s, checks)
        full.append(tdcr_plan(s, np.asarray(s.goal), seed + i))
        found.append(g is not None)
        if g is None:  # the harness's IK found no goal configuration: no search-only query
            no_goal += 1
            continue
        iks.append(t_ik)
        same.append(tdcr_plan(s, g, seed + i))
        if peer:
            theirs.append(ompl_plan(s, g, checks))
    out: Dict[str, Dict[str, Any]] = {}
    ms = lambda x: 1e3 * x  # noqa: E731
    out["tdcr whole query"] = {
        **_times(full),
        "ik_ms": ms(_median(full, "ik")),
        "search_ms": ms(_median(full, "search")),
        "shortcut_ms": ms(_median(full, "shortcut")),
        "certify_ms": ms(_median(full, "certify")),
        "states": _median(full, "states"),
        "motions": _median(full, "motions"),
    }
    for m in (3, 4, 5):
        sub = [r for r, s in zip(full, scenes) if s.robot.n_segments == m]
        if sub:
            out[f"tdcr whole query m={m}"] = {"scenes": len(sub), **_times(sub)}
    if not same:  # the harness's IK found no goal configuration on any scene: no peer rows
        out["goal IK (for OMPL)"] = {"no_goal_config": no_goal}
        return out
    out["tdcr search only"] = {
        "scenes": len(same),
        "median_ms": ms(_median(same, "time")),
        "search_ms": ms(_median(same, "search")),
        "certify_ms": ms(_median(same, "certify")),
        **_success(same),
        "states": _median(same, "states"),
        "motions": _median(same, "motions"),
    }
    out["goal IK (for OMPL)"] = {"median_ms": ms(statistics.median(iks)), "no_goal_config": no_goal}
    if peer:
        whole = [dict(t, time=t["time"] + k) for t, k in zip(theirs, iks)]
        # OMPL's whole query fails where the harness's IK found no goal configuration
        with_g = [f for f, has in zip(full, found) if has]
        out["ompl search only"] = {
            **_times(theirs),
            "setup_ms": ms(_median(theirs, "setup")),
            "shortcut_ms": ms(_median(theirs, "simplify")),
            "inside_checks_ms": ms(_median(theirs, "inside")),
            "callbacks_ms": ms(_median(theirs, "callbacks")),
            "inside_share": statistics.median(t["inside"] / t["time"] for t in theirs if t["time"] > 0),
            "states": _median(theirs, "states"),
            "motions": _median(theirs, "motions"),
        }
        fails = [{"success": False, "time": LIMIT}] * no_goal
        out["ompl whole query (+ IK)"] = {"median_ms": ms(_median(whole + fails, "time")), **_success(whole + fails)}
        out["ratio ompl/tdcr"] = {
            "whole": _ratio(with_g, whole, "time", "time"),
            "search_only": _ratio(same, theirs, "time", "time"),
            "search_only_vs_tdcr_search": _ratio(same, theirs, "search", "time"),
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=12, help="generated scenes (m = 3, 4, 5 mixed)")
    ap.add_argument("--hard", type=int, default=12, help="hard generated scenes")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    try:
        from ompl import util as ou

        ou.RNG.setSeed(args.seed + 1)  # once, before OMPL draws anything
        peer = True
    except ImportError:
        peer = False
        print("ompl is not installed (pip install ompl): tdcr alone")
    groups = [("scenes", goal_scenes(args.scenes, args.seed)), ("hard", goal_scenes(args.hard, args.seed, hard=True))]
    for label, scenes in groups:
        if not scenes:
            continue
        print(f"== {label}: {len(scenes)} scenes")
        for name, row in run_group(scenes, args.seed, peer).items():
            cells = ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items())
            print(f"{name:26s} {cells}")


if __name__ == "__main__":
    main()
