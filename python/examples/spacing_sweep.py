#!/usr/bin/env python3
"""How the dome's fit and energy change with the plate separation (spacing factor s/t):

    PYTHONPATH=build/python python3 python/examples/spacing_sweep.py [--plot sweep.png]

Deploys the bundled dome once, then re-solves that state at each spacing factor (the authors' way
of sweeping it, `deploy --from`). Plots with matplotlib when it is installed; prints a table
either way.
"""
import argparse
import pathlib

import umbrella_fab as uf

ROOT = pathlib.Path(__file__).resolve().parents[2]
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--factors", default="5,5.5,6,6.5,7", help="spacing factors s/t, comma-separated")
parser.add_argument("--plot", default="spacing-sweep.png", help="figure to write (needs matplotlib)")
args = parser.parse_args()

design = uf.Design.from_target(ROOT / "samples/targets/hemisphere.obj", cell_size=190, anchor="cell",
                               clip="centroid")
state = uf.deploy(design, subdivisions=5, tolerance=1e-6)
rows = []
for s in (float(f) for f in args.factors.split(",")):
    state = uf.deploy(state, spacing_factor=s)  # from the previous equilibrium
    rows.append((s, 100 * state.deviation["max_rel"], 100 * state.deviation["mean_rel"], state.energy))
    print(f"s/t = {s:4.1f}: deviation max {rows[-1][1]:.3f} %, mean {rows[-1][2]:.3f} %, "
          f"energy {', '.join(f'{k} {v:.3e}' for k, v in state.energy.items())}")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no plot (apt-get install python3-matplotlib)")
else:
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot([r[0] for r in rows], [r[1] for r in rows], "o-", label="max")
    ax.plot([r[0] for r in rows], [r[2] for r in rows], "s--", label="mean")
    ax.set_xlabel("spacing factor s / t")
    ax.set_ylabel("deviation, % of the target diagonal")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.plot, dpi=150)
    print(f"plot -> {args.plot}")
