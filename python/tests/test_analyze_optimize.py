"""analyze and optimize on the dome: the CLI's analysis of the same state, an optimisation that
lowers its objective, and the errors."""
import json

import numpy as np
import pytest

import umbrella_fab as uf
from conftest import QUICK, cli_error, run_cli


def test_analysis_equals_the_clis_of_the_same_state(dome_deployed, tmp_path):
    state = tmp_path / "deployed.json"
    dome_deployed.save(state)
    report = tmp_path / "analysis.json"
    run_cli("analyze", state, "--modes", "2", "--path", "2", "--report", report)
    cli = json.loads(report.read_text())
    seen = []
    a = uf.analyze(dome_deployed, modes=2, path=2, plot=tmp_path / "path.svg", csv=tmp_path / "path.csv",
                   callback=lambda f, what: seen.append(what))
    assert seen == ["stiffness modes", "deployment path"]
    assert a["plates"]["tensile_count"] == cli["plates"]["tensile_count"]
    py_forces = [p["compressive_force"] for p in a["plates"]["per_plate"]]
    cli_forces = [p["compressive_force"] for p in cli["plates"]["per_plate"]]
    assert len(py_forces) == 2 * 37
    np.testing.assert_allclose(py_forces, cli_forces, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a["stiffness"]["eigenvalues"], cli["stiffness"]["eigenvalues"], rtol=1e-6)
    assert a["stiffness"]["rigid_modes"] == 6
    assert len(a["mode_vectors"]) == len(a["stiffness"]["eigenvalues"])
    assert a["mode_vectors"][0].shape == (dome_deployed.x.size,)
    assert len(a["deployment_path"]["samples"]) == len(cli["deployment_path"]["samples"])
    assert (tmp_path / "path.csv").read_text().startswith("# units")


def test_analysis_refuses_a_state_that_is_not_an_equilibrium(dome, tmp_path):
    # Deployed without the final check under a strong attraction: it still pulls, so |g| of the
    # analysed energy (without it) is far from zero (measured: 0.04, the limit 1e-3).
    pulled = uf.deploy(dome, final_check=False, attraction=100.0, **QUICK)
    state = tmp_path / "pulled.json"
    pulled.save(state)
    message = cli_error("analyze", state, "--modes", "0", "--report", tmp_path / "a.json")
    with pytest.raises(ValueError, match="not an equilibrium of its scene") as e:
        uf.analyze(uf.Deployment.load(state), modes=0)
    assert str(e.value) == message
    with pytest.raises(ValueError, match="--modes"):
        uf.analyze(pulled, modes=-1)


def test_optimize_lowers_the_objective_and_returns_a_design(dome, dome_deployed):
    records = []
    opt, report = uf.optimize(dome_deployed, max_iterations=2, callback=records.append)
    assert isinstance(opt, uf.Design)
    assert report["format"] == "umbrella-fab/optimize-report"
    assert 1 <= report["iterations"] <= 2
    # One record for the start (iteration 0), then one per accepted iteration.
    assert [r["iteration"] for r in records] == list(range(report["iterations"] + 1))
    assert report["objective_after"]["total"] < report["objective_before"]["total"]
    # Two iterations are fewer than the stopping rule's window: the cap stops, and says so.
    assert report["status"] == "MAX_ITERATIONS"
    assert "cap of 2 accepted iterations" in report["stop_reason"]
    # Rejections split into failed re-solves and trials beyond the height-step limit.
    assert report["failed_equilibria"] + report["step_limit_rejections"] <= report["rejected_evaluations"]
    assert not np.allclose(opt.heights, dome.heights)
    assert opt.heights.min() >= 32 - 1e-9  # bounded below by min_height
    np.testing.assert_array_equal(opt.segments, dome.segments)
    # The optimised design deploys (run's validate stage).
    assert uf.deploy(opt, **QUICK).converged


def test_optimize_with_a_fixed_height_step_limit(dome_deployed):
    # Issue 22: adapt_height_step=False keeps --max-height-step fixed; with one Newton step per
    # re-solve the first trial fails either way, and the fixed limit never rejects the line search's
    # shorter trials unsolved.
    _, adapted = uf.optimize(dome_deployed, max_iterations=1, equilibrium_iterations=1)
    _, fixed = uf.optimize(dome_deployed, max_iterations=1, equilibrium_iterations=1, adapt_height_step=False)
    assert adapted["failed_equilibria"] >= 1 and fixed["failed_equilibria"] >= 1
    assert fixed["step_limit_rejections"] <= adapted["step_limit_rejections"]
    assert adapted["step_limit_rejections"] >= 1


def test_optimize_bad_input(dome, dome_deployed):
    with pytest.raises(ValueError, match="algorithm"):
        uf.optimize(dome_deployed, algorithm="simplex")
    with pytest.raises(ValueError):
        uf.optimize(dome_deployed, max_iterations=0)
    with pytest.raises(ValueError, match="convergence window"):
        uf.optimize(dome_deployed, converge_window=-1)
    with pytest.raises(ValueError, match="--subdivisions"):
        uf.optimize(dome_deployed, subdivisions=7)
    with pytest.raises(TypeError):
        uf.optimize(dome_deployed, iterations=3)
    with pytest.raises(ValueError, match="fit power"):
        uf.optimize(dome_deployed, fit_power=3)
    with pytest.raises(ValueError, match="lead-in window"):
        uf.optimize(dome_deployed, fit_power=12, lead_in_window=-1)
    with pytest.raises(ValueError, match="needs a final stage on the full one"):
        uf.optimize(dome_deployed, lead_in_subdivisions=5)


def test_optimize_max_deviation_stage_is_reported(dome_deployed):
    # Issue 22: a last stage with the fit's distances to the power 8; one iteration per stage.
    _, report = uf.optimize(dome_deployed, max_iterations=1, fit_power=8, fit_power_weight=1e8)
    (stage,) = [s for s in report["stages"] if s["name"] == "fit_power"]
    assert stage["from_iteration"] == 1
    assert report["iterations"] == 2
    assert stage["objective_start"]["total"] > 0
    assert 0 < stage["deviation_max_rel_start"] < 0.02


def test_optimize_lead_in_on_a_cheaper_rod_model(dome):
    # Issue 22: the least-squares stage on 5 edges per segment, the polish on the deployed model's 6.
    deployed = uf.deploy(dome, subdivisions=6, tolerance=1e-6)
    _, report = uf.optimize(deployed, max_iterations=2, coarse_tolerance=1e-4, lead_in_subdivisions=5)
    assert [s["name"] for s in report["stages"]] == ["first", "polish"]
    assert [s["edges_per_segment"] for s in report["stages"]] == [5, 6]
    assert report["iterations"] == sum(s["iterations"] for s in report["stages"])
    assert 0 < report["deviation_after"]["max_rel"] < 0.0134  # below the input's 1.34 %


def test_plan_of_the_dome_is_every_spacer_at_once(dome_deployed):
    # Issue 18: the plan from the flat assembly to the deployed dome (bowed the target's way, all
    # spacers at once), the state it ends in, and bad arguments refused before any solve.
    plan, final = uf.plan(dome_deployed, orders=False, supports=[])
    assert plan["format"] == "umbrella-fab/plan"
    assert plan["reaches_target"] is True
    assert plan["procedure"]["name"] == "all at once"
    assert plan["final"]["distance_to_target"] < plan["same_tolerance"]
    assert abs(plan["final"]["deviation"]["max_rel"] - plan["target"]["deviation"]["max_rel"]) < 1e-3
    assert final.joints.shape == dome_deployed.joints.shape
    with pytest.raises(ValueError, match="supports"):
        uf.plan(dome_deployed, supports=[2])
    with pytest.raises(ValueError, match="same_tolerance"):
        uf.equilibria(dome_deployed, same_tolerance=0)
