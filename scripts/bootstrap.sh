#!/usr/bin/env bash
# Set-up in one command (the two commands at the top of README.md):
#   ./scripts/bootstrap.sh sample   install what is missing, build, run the main job on the bundled dome
#   ./scripts/bootstrap.sh test     install what is missing, build everything, run the whole test suite
# Works as root (no sudo needed) and as a user with sudo (asked for apt-get only, by install-deps.sh).
# Environment: CI=true makes warnings errors; BUILD_DIR (default: build); JOBS (default: all cores).
set -euo pipefail

usage() {
  echo "usage: $0 sample|test" >&2
  echo "  sample  build umbrella-fab and run the main job (umbrella-fab run) on the bundled dome target (out/dome/)" >&2
  echo "  test    build everything and run the whole test suite (ctest)" >&2
  exit 1
}
[ $# -eq 1 ] || usage
mode=$1
case "$mode" in
  sample | test) ;;
  -h | --help) usage ;;
  *) echo "bootstrap: unknown mode '$mode'" >&2; usage ;;
esac

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
build=${BUILD_DIR:-build}
jobs=${JOBS:-$(nproc)}
# Warnings are errors in CI. Elsewhere a new build folder starts with them off and an existing one
# keeps its setting, so `test` then `sample` (or the reverse) never rebuilds everything.
werror_flag=()
if [ "${CI:-}" = "true" ]; then
  werror_flag=(-DUMBRELLA_WERROR=ON)
elif [ ! -f "$build/CMakeCache.txt" ]; then
  werror_flag=(-DUMBRELLA_WERROR=OFF)
fi

step() { printf '\n==> [%4ds] %s\n' "$SECONDS" "$*"; }
SECONDS=0

step "Debian packages (scripts/install-deps.sh)"
./scripts/install-deps.sh

# Ninja and Release always; the top-level CMakeLists.txt uses ccache by itself when it is installed.
step "configure: $build/ (Ninja, Release, ${werror_flag[*]:-warnings-as-errors setting kept}, ccache: $(command -v ccache || echo none))"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${werror_flag[@]}"

if [ "$mode" = sample ]; then
  # The Python module too when CMake found Python 3 and pybind11 (README, "From Python").
  targets=(umbrella-fab)
  if grep -q "umbrella_python" "$build/build.ninja"; then targets+=(umbrella_python); fi
  step "build ${targets[*]} ($jobs jobs)"
  cmake --build "$build" --target "${targets[@]}" -j "$jobs"
  step "main job on the bundled dome: target surface -> design -> deploy -> optimise -> plan -> validate -> fabrication files -> report"
  out=out/dome
  "$build/cli/umbrella-fab" run samples/targets/hemisphere.obj -o "$out" --config samples/run/dome.json --quick
  step "done"
  echo "open $root/$out/report.html (self-contained). Outputs in $root/$out, all lengths in mm:"
  echo "  design/     design.json, flat.svg (flattened grid, scale factors), summary.json"
  echo "  preview/    deployment of the initial design: deployed.json, deployed.ply, report.json"
  echo "  optimize/   design.json with optimised heights, report.json (history), released.json (its equilibrium)"
  echo "  plan/       plan.json: how to deploy from the flat assembly to that equilibrium (steps, supports)"
  echo "  validate/   deployment of the optimised design (pinned, no attraction), analysis.json, spacers.json"
  echo "  fab/        umbrella.step, umbrella.stl (one-piece print), spacers.stl, bom.csv/json, export.json"
  echo "  layout/     bed01.stl/.svg + bed.json (SLS build volume) or sheets + layout.json (CNC)"
  echo "  run.json    stages, times, deviations and the settings used"
  if [ -d "$build/python" ]; then
    echo "From Python: PYTHONPATH=$build/python python3 python/examples/dome.py (README, \"From Python\")"
  fi
else
  step "build everything ($jobs jobs)"
  cmake --build "$build" -j "$jobs"
  step "run the whole test suite"
  # One OpenMP thread per test process: ctest already runs one test per core, and oversubscribed
  # OpenMP threads spin (measured: the extremes and scene tests 68 s instead of 4.6 s).
  OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} ctest --test-dir "$build" --output-on-failure --no-tests=error -j "$jobs"
  step "all tests passed"
fi
