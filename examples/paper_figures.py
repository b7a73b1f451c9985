"""Reproduce the paper's Figs 4–6 with DCM and print the metrics table.

    python examples/paper_figures.py [OUT_DIR]

For each scenario (geometry in ``tdcr.scenarios``; the paper gives none, ERRATA E20) this
plans the motion, plans the same scene with α = 0 (no obstacle avoidance) for comparison,
prints max tip position error, max orientation error, min clearance and run time, and writes
a figure with the arm at several times and the obstacles to OUT_DIR (default ``paper-figures``).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from tdcr import plot, scenarios


def main(out: Path) -> list:
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    header = (
        f"{'scene':<6} {'tip err [mm]':>12} {'ori err [deg]':>13} {'clearance [mm]':>15} "
        f"{'α=0 clearance [mm]':>19} {'time [ms]':>9}"
    )
    print(header)
    print("-" * len(header))
    for name in scenarios.NAMES:
        sc = scenarios.get(name)
        plan = sc.run()
        m = scenarios.metrics(plan)
        base = sc.run(alphas=[0.0] * len(sc.points)).min_clearance if sc.points else math.inf
        ori = m["max_tip_orientation_error_deg"]
        print(
            f"{name:<6} {m['max_tip_position_error_m'] * 1e3:12.2e} "
            f"{'free' if math.isnan(ori) else f'{ori:.2e}':>13} "
            f"{m['min_clearance_m'] * 1e3:15.1f} {base * 1e3:19.1f} {m['run_time_s'] * 1e3:9.1f}"
        )
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
        plot.plot_plan(plan, ax=ax)
        ax.set_title(f"{name}: {sc.robot.n_segments} segments, DCM")
        fig.savefig(out / f"{name}.png", dpi=90)
        plt.close(fig)
        rows.append((name, m, base))
    return rows


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("paper-figures"))
