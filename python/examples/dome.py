#!/usr/bin/env python3
"""The bundled dome from its target to fabrication files, as `umbrella-fab run --quick` does:

    PYTHONPATH=build/python python3 python/examples/dome.py [OUTPUT_DIR]   (default out/dome-py)

Same stages, settings and file names as
`umbrella-fab run samples/targets/hemisphere.obj -o out/dome --config samples/run/dome.json --quick`
(design/, preview/, optimize/, validate/, fab/, layout/); only report.html and run.json, the
pipeline's own page and record, are not written.
"""
import json
import pathlib
import sys

import umbrella_fab as uf

ROOT = pathlib.Path(__file__).resolve().parents[2]
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/dome-py")
for stage in ("design", "preview", "optimize", "validate", "fab", "layout"):
    (out / stage).mkdir(parents=True, exist_ok=True)
uf.set_log_level("info")

# design: samples/run/dome.json's settings (cell size 190 mm, a cell at the centre, cells clipped
# at their centroid): 37 umbrellas.
design = uf.Design.from_target(ROOT / "samples/targets/hemisphere.obj", cell_size=190, anchor="cell",
                               clip="centroid", name="hemisphere")
design.save(out / "design/design.json")
design.write_flat_svg(out / "design/flat.svg")
(out / "design/summary.json").write_text(json.dumps(design.summary, indent=1))
print(f"design: {len(design.umbrellas)} umbrellas, heights {design.heights.min():.1f}..{design.heights.max():.1f} mm")

# preview and validate deployments: run's deploy settings (10 edges per segment, |g| < 1e-6).
DEPLOY = dict(subdivisions=10, tolerance=1e-6, max_iterations=300)


def deploy(d, stage):
    dep = uf.deploy(d, **DEPLOY)
    dep.save_report(out / stage / "report.json")
    dep.save(out / stage / "deployed.json")
    dep.save_mesh(out / stage / "deployed.ply")
    print(f"{stage}: {dep.report['newton_iterations']} Newton iterations, "
          f"deviation max {100 * dep.deviation['max_rel']:.3f} % of the target diagonal")
    return dep


preview = deploy(design, "preview")

# optimize: from the preview's equilibrium, 15 iterations (--quick).
optimized, report = uf.optimize(
    preview, max_iterations=15,
    callback=lambda r: print(f"  iteration {r['iteration']:2d}: J {r['objective']:.4e}, "
                             f"deviation max {100 * r['deviation_max_rel']:.3f} %"))
optimized.save(out / "optimize/design.json")
(out / "optimize/report.json").write_text(json.dumps(report, indent=1))

validated = deploy(optimized, "validate")

# analyze (quick: 6 modes, 8 path intervals) the validated state as run reads it back.
analysis = uf.analyze(uf.Deployment.load(out / "validate/deployed.json"), modes=6, path=8,
                      plot=out / "validate/path.svg")
analysis.pop("mode_vectors")
(out / "validate/analysis.json").write_text(json.dumps(analysis, indent=1))
print(f"analyze: {analysis['plates']['tensile_count']} plates in tension, "
      f"lowest non-rigid stiffness {analysis['stiffness']['lowest_nontrivial']:.4g}")

# export and layout for one-piece SLS printing (run's default process).
exported = uf.export(optimized, "sls-pa12", step=out / "fab/umbrella.step", stl=out / "fab/umbrella.stl",
                     spacers=out / "fab/spacers.stl", bom=out / "fab/bom.csv")
(out / "fab/export.json").write_text(json.dumps(exported, indent=1))
bed = uf.layout(optimized, out / "layout", "sls-pa12")
print(f"export: {exported['parts']} parts; layout: {len(bed['beds'])} bed(s) -> {out}")
