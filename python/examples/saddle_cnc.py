#!/usr/bin/env python3
"""The authors' saddle for CNC: import, deploy, then DXF sheets, G-code and a nested layout.

    PYTHONPATH=build/python python3 python/examples/saddle_cnc.py [OUTPUT_DIR]   (default out/saddle-cnc)
"""
import pathlib
import sys

import umbrella_fab as uf

ROOT = pathlib.Path(__file__).resolve().parents[2]
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/saddle-cnc")
out.mkdir(parents=True, exist_ok=True)

saddle = uf.Design.import_reference(ROOT / "data/reference/saddle_5t.json.gz")
print(f"{saddle}: heights {saddle.heights.min():.1f}..{saddle.heights.max():.1f} mm")
try:
    dep = uf.deploy(saddle, tolerance=1e-6, callback=lambda it, e, g: it % 20 or print(f"  Newton {it}: |g| {g:.2e}"))
except uf.SolverError as e:  # the report says why (e.report["reason"], e.report["rounds"])
    sys.exit(f"saddle: {e}")
print(f"deployed: deviation max {100 * dep.deviation['max_rel']:.3f} %, energy {dep.energy}")
dep.save(out / "deployed.json")

# The spacers of a Deployment hold the separation of its scene.
rep = uf.export(dep, "cnc-pp-pmma", dxf_dir=out / "parts", bom=out / "bom.csv", step=out / "saddle.step")
lay = uf.layout(saddle, out / "sheets", "cnc-pp-pmma", sheet=(1000, 600), gcode=out / "gcode")
for s in lay["sheets"]:
    print(f"sheet {s.get('dxf', '?')}: {s.get('material', '?')}, {len(s.get('parts', []))} parts")
print(f"{rep['parts']} parts -> {out}")
