"""tdcr.plot benchmark: the time of ``animate_plan`` at its defaults on a 1,001-step plan.

The plan is the Fig 5 scene (m = 5, one sphere, 1,001 samples; planned once, not timed).
Timed: ``tdcr.plot.animate_plan(plan, "plan.gif")`` with its defaults (60 frames, 80 dpi,
5 × 5 in), wall time, median over ``--repeat`` runs, and the GIF's size. The goal: seconds, not
minutes (the unit test checks the work instead: 60 frames, each rendered once). Nothing is
asserted.

    python benchmarks/plot.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from tdcr import plot, scenarios


def animate_default(repeat: int = 3) -> dict:
    """Median wall time (s) of one default animate_plan of the Fig 5 plan, and the GIF size."""
    plan = scenarios.fig5().run()
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "plan.gif"
        for _ in range(repeat):
            t0 = time.perf_counter()
            res = plot.animate_plan(plan, out)
            times.append(time.perf_counter() - t0)
        size = out.stat().st_size / 1e6
    return {"samples": len(plan.t), "frames": res.n_frames, "median_s": statistics.median(times), "size_mb": size}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    r = animate_default(args.repeat)
    print(
        f"animate_plan, {r['samples']} samples → {r['frames']} frames: median {r['median_s']:.2f} s "
        f"over {args.repeat} runs, GIF {r['size_mb']:.2f} MB"
    )


if __name__ == "__main__":
    main()
