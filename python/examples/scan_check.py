#!/usr/bin/env python3
"""Scan validation with NumPy: a synthetic scan of the deployed dome (points on its beams and plates
with 0.3 mm of noise) measured against the target surface and against the simulated shape.

    PYTHONPATH=build/python python3 python/examples/scan_check.py [SCAN.ply]

With a scan file (.ply, .obj, .stl, mm) it measures that instead.
"""
import pathlib
import sys

import numpy as np

import umbrella_fab as uf

ROOT = pathlib.Path(__file__).resolve().parents[2]
design = uf.Design.from_target(ROOT / "samples/targets/hemisphere.obj", cell_size=190, anchor="cell",
                               clip="centroid")
deployed = uf.deploy(design, subdivisions=5, tolerance=1e-6)
if len(sys.argv) > 1:
    scan = sys.argv[1]
else:
    v, f = deployed.mesh
    rng = np.random.default_rng(1)
    tri = v[f[rng.integers(0, len(f), 20000)]]
    scan = np.einsum("ij,ijk->ik", rng.dirichlet([1, 1, 1], len(tri)), tri) + rng.normal(0, 0.3, (len(tri), 3))
# A hemisphere is symmetric under rotations about its axis: a scan of it fits the target surface
# equally well in many poses, and validate says so (SolverError) rather than pick one. The
# simulated structure (beams and plates) has no such symmetry.
for name, reference in (("target surface", design), ("simulated shape", deployed)):
    try:
        r = uf.validate(scan, target=reference)
    except uf.SolverError as e:
        print(f"against the {name}: {e}")
        continue
    d = r["deviation"]
    print(f"against the {name}: mean {d['mean']:.2f} mm, max {d['max']:.2f} mm, coverage "
          f"{100 * r['coverage']['share_of_target_area']:.0f} %")
