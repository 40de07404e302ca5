#!/usr/bin/env bash
# Set-up in one command (the two commands at the top of README.md):
#   ./scripts/bootstrap.sh sample   install what is missing, build, run the main job on the bundled dome
#   ./scripts/bootstrap.sh test     install what is missing, build everything, run the whole test suite
# Works as root (no sudo needed) and as a user with sudo (asked for apt-get only, by install-deps.sh).
# Environment: CI=true makes warnings errors; BUILD_DIR (default: build); JOBS (default: all cores).
set -euo pipefail

usage() {
  echo "usage: $0 sample|test" >&2
  echo "  sample  build umbrella-fab and run the main job on the bundled dome (outputs in out/dome/)" >&2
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
werror=OFF
if [ "${CI:-}" = "true" ]; then werror=ON; fi

step() { printf '\n==> [%4ds] %s\n' "$SECONDS" "$*"; }
SECONDS=0

step "Debian packages (scripts/install-deps.sh)"
./scripts/install-deps.sh

# Ninja and Release always; the top-level CMakeLists.txt uses ccache by itself when it is installed.
step "configure: $build/ (Ninja, Release, warnings as errors: $werror, ccache: $(command -v ccache || echo none))"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DUMBRELLA_WERROR="$werror"

if [ "$mode" = sample ]; then
  step "build umbrella-fab ($jobs jobs)"
  cmake --build "$build" --target umbrella-fab -j "$jobs"
  step "main job on the bundled dome: import, deploy, analyse, export for SLS printing"
  out=out/dome
  mkdir -p "$out"
  fab="$build/cli/umbrella-fab"
  "$fab" import-reference data/reference/hemisphere_5t.json.gz -o "$out/design.json" --summary "$out/summary.json"
  "$fab" deploy "$out/design.json" -o "$out/deployed.json" --report "$out/deploy-report.json" --mesh "$out/deployed.ply"
  "$fab" analyze "$out/deployed.json" --modes 10 --report "$out/analysis.json"
  "$fab" export "$out/design.json" --process sls-pa12 --step "$out/dome.step" --stl "$out/dome.stl" --bom "$out/bom.csv"
  step "done"
  echo "outputs in $root/$out (all lengths in mm):"
  echo "  design.json        the design (umbrella-fab/design v1)      summary.json  counts, heights, scale factors"
  echo "  deployed.json      deployed equilibrium                      deploy-report.json  convergence, energies, deviation"
  echo "  deployed.ply       deployed beams and plates (mesh)          analysis.json  plate forces, stiffness modes"
  echo "  dome.step/.stl     solids for one-piece SLS printing         bom*.csv/json  bill of materials, assembly map"
else
  step "build everything ($jobs jobs)"
  cmake --build "$build" -j "$jobs"
  step "run the whole test suite"
  ctest --test-dir "$build" --output-on-failure --no-tests=error -j "$jobs"
  step "all tests passed"
fi
