"""Design: from_target, load / save, import_reference, the arrays, and bad input."""
import json

import numpy as np
import pytest

import umbrella_fab as uf
from conftest import DOME_FLAGS, HEMISPHERE, SADDLE, cli_error, run_cli


def test_from_target_makes_the_sample_dome_as_the_cli_does(dome, tmp_path):
    assert len(dome.umbrellas) == 37
    out = tmp_path / "cli-dome.json"
    run_cli("design", HEMISPHERE, "-o", out, *DOME_FLAGS)
    cli = uf.Design.load(out)
    np.testing.assert_array_equal(dome.joints, cli.joints)
    np.testing.assert_array_equal(dome.segments, cli.segments)
    np.testing.assert_array_equal(dome.heights, cli.heights)
    assert dome.summary["umbrellas"] == 37
    assert dome.summary["units"] == "mm"


def test_arrays_have_the_designs_shapes_and_are_read_only_views(dome):
    nj, ns, nu = len(dome.joints), len(dome.segments), len(dome.umbrellas)
    assert dome.joints.shape == (nj, 3) and dome.joints.dtype == np.float64
    assert dome.segments.shape == (ns, 2) and dome.segments.min() >= 0 and dome.segments.max() < nj
    assert dome.umbrellas.shape == (nu, 2) and dome.umbrellas.max() < nj
    assert dome.heights.shape == (nu, 2)
    # The design's own minimum height: 32 mm per arm side.
    assert dome.heights.min() >= 32 - 1e-9
    assert len(dome.joint_kinds) == nj
    assert set(dome.joint_kinds) == {"plate_center", "plate_edge_rigid", "t_joint", "x_joint"} - (
        set() if "plate_edge_rigid" in dome.joint_kinds else {"plate_edge_rigid"})
    assert [k for k in dome.joint_kinds if k == "plate_center"] == ["plate_center"] * (2 * nu)
    for a in (dome.joints, dome.segments, dome.heights, dome.umbrellas):
        assert not a.flags.writeable
        assert a.base is not None  # a view into the Design, not a copy
    with pytest.raises(ValueError):
        dome.joints[0, 0] = 1.0
    # Top plate centres sit at z = +H_t in the rest state (core/design.hpp).
    top = dome.joints[dome.umbrellas[:, 0]]
    np.testing.assert_allclose(top[:, 2], dome.heights[:, 0], atol=1e-9)


def test_save_and_load_round_trip(dome, tmp_path):
    path = tmp_path / "d.json"
    dome.save(path)
    again = uf.Design.load(path)
    np.testing.assert_array_equal(again.joints, dome.joints)
    assert json.loads(path.read_text())["format"] == "umbrella-fab/design"
    assert uf.Design.from_json(dome.to_json()).name == dome.name


def test_with_heights_makes_a_changed_copy(dome):
    h = np.array(dome.heights) + 1.0
    d2 = dome.with_heights(h)
    np.testing.assert_allclose(d2.heights, h)
    np.testing.assert_allclose(dome.heights, h - 1.0)
    with pytest.raises(ValueError, match="heights"):
        dome.with_heights(h[:3])


def test_import_reference_reads_the_saddle_as_the_cli(saddle, tmp_path):
    out = tmp_path / "saddle.json"
    run_cli("import-reference", SADDLE, "-o", out)
    cli = uf.Design.load(out)
    np.testing.assert_array_equal(saddle.joints, cli.joints)
    np.testing.assert_array_equal(saddle.heights, cli.heights)
    assert saddle.summary is None


def test_from_target_takes_vertex_and_face_arrays(dome):
    v, f = dome.target
    d = uf.Design.from_target((v, f), cells=4)
    assert len(d.umbrellas) > 3
    assert d.target[0].shape[1] == 3


def test_flat_svg(dome, tmp_path):
    dome.write_flat_svg(tmp_path / "flat.svg")
    assert (tmp_path / "flat.svg").read_text().lstrip().startswith("<")
    with pytest.raises(ValueError, match="from_target"):
        uf.Design.import_reference(SADDLE).write_flat_svg(tmp_path / "x.svg")


def test_bad_input_raises_the_cli_message(tmp_path):
    missing = tmp_path / "missing.obj"
    message = cli_error("design", missing, "-o", tmp_path / "o.json")
    with pytest.raises(OSError) as e:
        uf.Design.from_target(missing)
    assert str(e.value) == message
    message = cli_error("design", HEMISPHERE, "-o", tmp_path / "o.json", "--anchor", "middle")
    with pytest.raises(ValueError) as e:
        uf.Design.from_target(HEMISPHERE, anchor="middle")
    assert str(e.value) == message
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": "umbrella-fab/design", "version": 1, "params": {"thickness_mm": 1e999999}}')
    message = cli_error("deploy", broken, "-o", tmp_path / "o.json")
    with pytest.raises(ValueError) as e:
        uf.Design.load(broken)
    assert str(e.value) == message
    with pytest.raises(TypeError, match="unexpected keyword argument 'cellz'"):
        uf.Design.from_target(HEMISPHERE, cellz=3)
    with pytest.raises(ValueError, match="vertices"):
        uf.Design.from_target((np.zeros((4, 2)), np.zeros((1, 3), int)))
