"""deploy and Deployment: the same equilibrium as the CLI, the report, errors, the GIL."""
import json
import threading
import time

import numpy as np
import pytest

import umbrella_fab as uf
from conftest import QUICK, QUICK_FLAGS, SOURCE, cli_error, run_cli


def test_the_dome_deploys_as_with_the_cli(dome, dome_file, dome_deployed, tmp_path):
    out, rep = tmp_path / "deployed.json", tmp_path / "report.json"
    run_cli("deploy", dome_file, "-o", out, "--report", rep, *QUICK_FLAGS)
    cli = json.loads(out.read_text())
    d = dome_deployed
    assert d.converged
    joints = np.array(cli["joints"])
    assert d.joints.shape == joints.shape == (len(dome.joints), 3)
    # Same library calls, same options: equal to round-off (OpenMP sums may reorder).
    np.testing.assert_allclose(d.joints, joints, rtol=0, atol=1e-9 * dome.target_bbox_diagonal)
    cli_report = json.loads(rep.read_text())
    assert d.report["newton_iterations"] == cli_report["newton_iterations"]
    assert d.deviation["max_rel"] == pytest.approx(cli_report["deviation"]["max_rel"], rel=1e-9)
    assert d.report["scene"] == cli_report["scene"]
    assert d.report["checks"]["ok"] == cli_report["checks"]["ok"]
    # The state written from Python is the CLI's file, to round-off.
    d.save(tmp_path / "py.json")
    py = json.loads((tmp_path / "py.json").read_text())
    np.testing.assert_allclose(np.array(py["segments"][3]), np.array(cli["segments"][3]), atol=1e-9)


def test_state_arrays_and_report(dome, dome_deployed):
    d = dome_deployed
    lines = d.centrelines
    assert len(lines) == len(dome.segments)
    assert all(c.shape == (QUICK["subdivisions"] + 1, 3) for c in lines)
    energy = dict(d.report["energy"])
    assert sum(d.energy.values()) == pytest.approx(energy.pop("total"), rel=1e-12)
    assert d.energy == energy
    assert all(np.isfinite(v) for v in d.energy.values())
    dev = d.deviation
    assert 0 < dev["mean_rel"] <= dev["max_rel"] < 0.05
    assert dev["per_point_mm"].max() == pytest.approx(dev["max_rel"] * dev["bbox_diagonal_mm"], rel=1e-9)
    assert not dev["per_point_mm"].flags.writeable
    x = d.x
    assert x.base is not None and not x.flags.writeable and x.size == d.report["dofs"]
    assert d.design.joints.shape == dome.joints.shape
    v, f = d.mesh
    assert v.shape[1] == 3 and f.max() < len(v)


def test_a_deployment_saved_and_loaded_is_the_same_state(dome_deployed, tmp_path):
    p = tmp_path / "deployed.json"
    dome_deployed.save(p)
    again = uf.Deployment.load(p)
    np.testing.assert_array_equal(again.joints, dome_deployed.joints)
    assert again.report is None
    with pytest.raises(ValueError, match="read from a file"):
        again.deviation
    # Re-solving a converged state (deploy --from) stays where it is.
    again2 = uf.deploy(again)
    np.testing.assert_allclose(again2.joints, dome_deployed.joints, atol=1e-6)


def test_a_scene_file_or_document_sets_the_deployment(dome, dome_file, tmp_path):
    scene = SOURCE / "samples" / "scenes" / "quick-preview.json"
    out = tmp_path / "preview.json"
    run_cli("deploy", dome_file, "--scene", scene, "-o", out)
    d = uf.deploy(dome, scene)
    np.testing.assert_allclose(d.joints, np.array(json.loads(out.read_text())["joints"]), atol=1e-9 * 3000)
    assert d.scene["solver"]["subdivisions"] == 5
    doc = json.loads(scene.read_text())
    d2 = uf.deploy(dome, doc)
    np.testing.assert_array_equal(d2.joints, d.joints)
    # A keyword option overrides the scene's setting (as a flag does).
    with pytest.raises(uf.SolverError) as e:
        uf.deploy(dome, doc, max_iterations=1)
    assert e.value.report["scene"]["solver"]["max_iterations"] == 1
    assert e.value.report["scene"]["solver"]["subdivisions"] == 5
    # NumPy numbers are JSON numbers; a value JSON has no form for is refused naming its place.
    doc["solver"]["subdivisions"] = np.int64(6)
    with pytest.raises(uf.SolverError) as e:
        uf.deploy(dome, doc, max_iterations=1)
    assert e.value.report["scene"]["solver"]["subdivisions"] == 6
    with pytest.raises(ValueError, match=r"scene.solver.weights\[0\]: object is not a JSON value"):
        uf.deploy(dome, {**doc, "solver": {"weights": [object()]}})


def test_non_convergence_raises_solver_error_with_the_report(saddle, tmp_path):
    design = tmp_path / "saddle.json"
    saddle.save(design)
    message = cli_error("deploy", design, "-o", tmp_path / "o.json", "--max-iterations", "2", expect=3)
    with pytest.raises(uf.SolverError) as e:
        uf.deploy(saddle, max_iterations=2)
    assert message.startswith(str(e.value))
    assert str(e.value).startswith("deployment did not converge: ")
    assert e.value.report["converged"] is False
    assert e.value.report["dofs"] == 13115  # the authors' count for the saddle
    assert isinstance(e.value, RuntimeError)


def test_bad_input_raises_value_error_with_the_cli_message(dome, dome_file, tmp_path):
    scene = tmp_path / "bad-scene.json"
    scene.write_text('{"format": "umbrella-fab/scene", "version": 1, "gravity": {"density": -3}}')
    message = cli_error("deploy", dome_file, "--scene", scene, "-o", tmp_path / "o.json")
    with pytest.raises(ValueError) as e:
        uf.deploy(dome, scene)
    assert str(e.value) == message
    missing = tmp_path / "missing.json"
    message = cli_error("deploy", missing, "-o", tmp_path / "o.json")
    with pytest.raises(OSError) as e:
        uf.deploy(str(missing))
    assert str(e.value) == message
    with pytest.raises(ValueError, match="scene.gravity"):
        uf.deploy(dome, {"format": "umbrella-fab/scene", "version": 1, "gravity": "sometimes"})
    with pytest.raises(TypeError, match="unexpected keyword argument 'tolerence'"):
        uf.deploy(dome, tolerence=1e-6)
    with pytest.raises(ValueError):
        uf.deploy(dome, subdivisions=2)


def test_progress_callback_sees_every_iteration_and_can_stop_the_solve(dome):
    seen = []
    d = uf.deploy(dome, callback=lambda it, energy, g: seen.append((it, energy, g)), **QUICK)
    assert len(seen) >= d.report["newton_iterations"] > 0
    assert all(g >= 0 and np.isfinite(e) for _, e, g in seen)

    class Stop(Exception):
        pass

    def stop(it, energy, g):
        if it >= 3:
            raise Stop()

    with pytest.raises(Stop):
        uf.deploy(dome, callback=stop, **QUICK)


def run_beside_a_python_thread(f):
    """Runs f() while a Python thread ticks; returns (f's seconds, the longest time the thread
    could not run while f ran). A call that holds the GIL stops the thread for all its time."""
    ticks = []
    running, done = threading.Event(), threading.Event()

    def ticker():
        running.set()
        while not done.is_set():
            ticks.append(time.perf_counter())
            for _ in range(100):  # some bytecode between two ticks
                pass

    t = threading.Thread(target=ticker)
    t.start()
    running.wait()
    try:
        t0 = time.perf_counter()
        f()
        t1 = time.perf_counter()
    finally:
        done.set()
        t.join()
    inside = [t0] + [x for x in ticks if t0 <= x <= t1] + [t1]
    return t1 - t0, max(b - a for a, b in zip(inside, inside[1:]))


def test_a_two_thread_solve_does_not_hold_the_gil(dome):
    threads = uf.num_threads()
    uf.set_num_threads(2)
    try:
        result = []
        seconds, longest_stop = run_beside_a_python_thread(
            lambda: result.append(uf.deploy(dome, weights=[0.01, 1], final_check=False, **QUICK)))
    finally:
        uf.set_num_threads(max(threads, 1))
    assert result[0].converged and result[0].report["scene"]["solver"]["subdivisions"] == 5
    assert seconds > 0.2
    # The thread ran throughout the solve (stopped at most by the scheduler and the short
    # callbacks that take the GIL back), where a solve holding the GIL stops it for all its time.
    assert longest_stop < 0.25 * seconds, (longest_stop, seconds)


def test_the_gil_measurement_sees_a_call_that_holds_the_gil():
    # The measurement itself: sum() over a range runs in C holding the GIL.
    seconds, longest_stop = run_beside_a_python_thread(lambda: sum(range(30_000_000)))
    assert longest_stop > 0.5 * seconds, (longest_stop, seconds)
