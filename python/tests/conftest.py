"""Shared fixtures of the umbrella_fab tests: the bundled dome (samples/) and the authors' saddle
(data/reference/), the CLI to compare with, and small solves so the suite stays short.

Run through ctest (python.* tests), which sets PYTHONPATH to build/python and UMBRELLA_CLI; run by
hand: PYTHONPATH=build/python UMBRELLA_CLI=build/cli/umbrella-fab python3 -m pytest python/tests
"""
import os
import pathlib
import subprocess

import pytest

import umbrella_fab as uf

SOURCE = pathlib.Path(os.environ.get("UMBRELLA_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
HEMISPHERE = SOURCE / "samples" / "targets" / "hemisphere.obj"
SADDLE = SOURCE / "data" / "reference" / "saddle_5t.json.gz"
# The sample's design settings (samples/run/dome.json): a 37-umbrella dome.
DOME_OPTIONS = dict(cell_size=190, anchor="cell", clip="centroid", name="dome")
DOME_FLAGS = ["--cell-size", "190", "--anchor", "cell", "--clip", "centroid"]
# Short solves: 5 edges per segment and |g| < 1e-6 (run's deploy tolerance).
QUICK = dict(subdivisions=5, tolerance=1e-6)
QUICK_FLAGS = ["--subdivisions", "5", "--tolerance", "1e-6"]


def cli_path():
    p = os.environ.get("UMBRELLA_CLI", str(SOURCE / "build" / "cli" / "umbrella-fab"))
    if not os.path.exists(p):
        pytest.skip(f"the CLI {p} is not built")
    return p


def run_cli(*args, expect=0):
    """Runs umbrella-fab; returns (exit code, stderr). Fails when the code is not `expect`."""
    r = subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == expect, f"umbrella-fab {' '.join(map(str, args))}: exit {r.returncode}\n{r.stderr}"
    return r.returncode, r.stderr


def cli_error(*args, expect=2):
    """The one-line message of a CLI failure (the text after "[error] ")."""
    _, err = run_cli(*args, expect=expect)
    lines = [line[len("[error] "):] for line in err.splitlines() if line.startswith("[error] ")]
    assert lines, err
    return lines[-1]


@pytest.fixture(scope="session")
def dome():
    return uf.Design.from_target(HEMISPHERE, **DOME_OPTIONS)


@pytest.fixture(scope="session")
def dome_file(dome, tmp_path_factory):
    path = tmp_path_factory.mktemp("dome") / "dome.json"
    dome.save(path)
    return path


@pytest.fixture(scope="session")
def saddle():
    return uf.Design.import_reference(SADDLE)


@pytest.fixture(scope="session")
def dome_deployed(dome):
    return uf.deploy(dome, **QUICK)
