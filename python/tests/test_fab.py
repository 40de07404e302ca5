"""export, layout and validate: the files the CLI writes, and bad input."""
import json

import numpy as np
import pytest

import umbrella_fab as uf
from conftest import QUICK, QUICK_FLAGS, cli_error, run_cli


def test_export_writes_the_files_the_cli_writes(dome, dome_file, tmp_path):
    cli_bom = tmp_path / "cli-bom.csv"
    run_cli("export", dome_file, "--process", "sls-pa12", "--bom", cli_bom)
    rep = uf.export(dome, "sls-pa12", bom=tmp_path / "bom.csv", spacers=tmp_path / "spacers.stl")
    assert (tmp_path / "bom.csv").read_text() == cli_bom.read_text()
    assert (tmp_path / "spacers.stl").stat().st_size > 84  # binary STL: header + triangles
    assert rep["umbrellas"] == 37
    assert str(tmp_path / "spacers.stl") in rep["files"]


def test_the_saddle_deploys_as_with_the_cli_and_is_exported_for_cnc(saddle, tmp_path):
    design, out = tmp_path / "saddle.json", tmp_path / "deployed.json"
    saddle.save(design)
    run_cli("deploy", design, "-o", out, *QUICK_FLAGS)
    dep = uf.deploy(saddle, **QUICK)
    cli = np.array(json.loads(out.read_text())["joints"])
    np.testing.assert_allclose(dep.joints, cli, rtol=0, atol=1e-9 * saddle.target_bbox_diagonal)
    # A Deployment's spacers hold the separation of its scene (export of a deployed state).
    rep = uf.export(dep, "cnc-pp-pmma", dxf_dir=tmp_path / "dxf")
    dxfs = sorted((tmp_path / "dxf").glob("*.dxf"))
    assert dxfs and rep["umbrellas"] == len(saddle.umbrellas) == 32
    lay = uf.layout(saddle, tmp_path / "sheets", "cnc-pp-pmma", sheet=(1000, 600))
    assert (tmp_path / "sheets" / "layout.json").exists()
    assert lay == json.loads((tmp_path / "sheets" / "layout.json").read_text())
    assert len(lay["sheets"]) >= 2  # PP arms and PMMA plates go on sheets of their own


def test_fab_bad_input(dome, tmp_path):
    with pytest.raises(ValueError, match="nothing to write"):
        uf.export(dome, "sls-pa12")
    with pytest.raises(ValueError, match="sheet: only for cnc profiles"):
        uf.layout(dome, tmp_path / "bed", "sls-pa12", sheet=(100, 100))
    with pytest.raises(ValueError, match="profile"):
        uf.export(dome, "no-such-process", bom=tmp_path / "b.csv")
    # Sizes and angles are numbers (the CLI's "1000x600" text is the CLI's).
    with pytest.raises(ValueError, match="sheet: needs 2 numbers"):
        uf.layout(dome, tmp_path / "s1", "cnc-pp-pmma", sheet=(1000,))
    with pytest.raises(ValueError, match="is not a sequence of numbers"):
        uf.layout(dome, tmp_path / "s2", "cnc-pp-pmma", sheet="1000x600")
    with pytest.raises(ValueError, match="rotations: 'ninety'"):
        uf.layout(dome, tmp_path / "s3", "cnc-pp-pmma", rotations="ninety")
    assert not (tmp_path / "s1").exists() and not (tmp_path / "s3").exists()


def test_layout_takes_sizes_and_angles_as_numbers(dome, tmp_path):
    lay = uf.layout(dome, tmp_path / "free", "cnc-pp-pmma", sheet=[600, 400], rotations="free")
    assert lay["sheet"] == {"width": 600.0, "height": 400.0}
    assert all(abs(p["rotation_deg"] / 15 - round(p["rotation_deg"] / 15)) < 1e-9 for p in lay["parts"])
    lay = uf.layout(dome, tmp_path / "two", "cnc-pp-pmma", rotations=[0, 180])
    assert {round(p["rotation_deg"]) % 360 for p in lay["parts"]} <= {0, 180}


def write_ply(path, points):
    lines = ["ply", "format ascii 1.0", f"element vertex {len(points)}", "property float x", "property float y",
             "property float z", "end_header"] + [f"{x:.6f} {y:.6f} {z:.6f}" for x, y, z in points]
    path.write_text("\n".join(lines) + "\n")


def test_validate_a_scan_as_the_cli(dome, dome_file, tmp_path):
    v, f = dome.target
    rng = np.random.default_rng(7)
    # A "scan": points on the target's triangles, 0.2 mm of noise along z.
    tri = v[f[rng.integers(0, len(f), 3000)]]
    w = rng.dirichlet([1, 1, 1], 3000)
    scan = np.einsum("ij,ijk->ik", w, tri) + np.c_[np.zeros((3000, 2)), rng.normal(0, 0.2, 3000)]
    ply = tmp_path / "scan.ply"
    write_ply(ply, scan)
    report = tmp_path / "validate.json"
    run_cli("validate", ply, "--design", dome_file, "--report", report)
    cli = json.loads(report.read_text())
    # The design the CLI reads (its file): the JSON round trip of the target moves it by round-off,
    # which the signed mean (a sum of nearly cancelling terms) would show.
    r = uf.validate(ply, target=uf.Design.load(dome_file), heatmap=tmp_path / "heat.ply")
    assert r["deviation"] == pytest.approx(cli["deviation"], rel=1e-9)
    assert r["reference_kind"] == "target"
    assert (tmp_path / "heat.ply").exists()
    r2 = uf.validate(np.loadtxt(ply, skiprows=7), target=dome.target)
    assert r2["deviation"]["mean"] < 1.0  # mm: the noise, not a registration failure
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        uf.validate(scan[:, :2], target=dome)
    missing = tmp_path / "missing.ply"
    message = cli_error("validate", missing, "--design", dome_file)
    with pytest.raises(OSError) as e:
        uf.validate(missing, target=dome)
    assert str(e.value) == message


def test_validate_against_the_simulated_shape(dome_deployed):
    v, f = dome_deployed.mesh
    r = uf.validate(v[::3], target=dome_deployed)
    assert r["reference_kind"] == "deployed"
    assert r["deviation"]["max"] < 1.0
