#!/usr/bin/env bash
# Fingerprint of what the bundled sample writes, to show that a change leaves the outputs alone
# (issue 23: "move, don't rewrite"). Runs the main job on the bundled dome (as `bootstrap.sh
# sample` does), then `export` and `layout` of its design with the CNC profile (DXF R12 and R2000,
# G-code, STEP) and with the SLS profile, and prints one line per output file: its SHA-256 after
# what changes from run to run is taken out (timings, dates, the temp folder), then its path.
#
#   scripts/sample-fingerprint.sh BUILD_DIR OUT_DIR > before.txt    # on the old commit
#   scripts/sample-fingerprint.sh BUILD_DIR OUT_DIR > after.txt     # on the new one
#   diff before.txt after.txt                                       # no output: identical
#
# Taken out: JSON keys that hold times (*seconds*, *time*, *_s, timings, date); in the HTML
# report the "... s" timings and the stage-time table; STEP's FILE_NAME time stamp and the order of
# its entities (OCCT numbers the colour styles differently from run to run); the random object
# UUIDs of 3MF files (compared unzipped). Needs jq and unzip.
set -euo pipefail
export OMP_NUM_THREADS=1  # one thread: sums in a fixed order, the same bytes every run
usage() { echo "usage: $0 BUILD_DIR OUT_DIR  |  $0 --existing OUT_DIR (fingerprint what is there)" >&2; exit 1; }
[ $# -eq 2 ] || usage
command -v jq >/dev/null || { echo "sample-fingerprint: needs jq (apt-get install jq)" >&2; exit 1; }
command -v unzip >/dev/null || { echo "sample-fingerprint: needs unzip (apt-get install unzip)" >&2; exit 1; }
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [ "$1" = --existing ]; then
  out=$(cd "$2" && pwd)
else
  bin=$(cd "$1" && pwd)/cli/umbrella-fab
  [ -x "$bin" ] || { echo "sample-fingerprint: $bin is not built" >&2; exit 1; }
  rm -rf "$2"
  mkdir -p "$2"
  out=$(cd "$2" && pwd)
  cd "$root"
  run() { "$bin" "$@" >/dev/null 2>>"$out/stderr.log"; }
  run run samples/targets/hemisphere.obj -o "$out/dome" --config samples/run/dome.json --quick
  design=$out/dome/optimize/design.json
  run export "$design" --process cnc-pp-pmma --dxf-dir "$out/cnc/r12" --gcode "$out/cnc/nc" \
    --step "$out/cnc/dome-cnc.step" --bom "$out/cnc/bom.csv"
  run export "$design" --process cnc-pp-pmma --dxf-dir "$out/cnc/r2000" --dxf-version r2000 \
    --gcode "$out/cnc/nc-linuxcnc" --gcode-dialect linuxcnc
  run export "$design" --process sls-pa12 --stl "$out/sls/dome.stl" --3mf "$out/sls/dome.3mf"
  run layout "$design" --process cnc-pp-pmma --sheet 1000x600 -o "$out/layout-cnc"
  run layout "$design" --process sls-pa12 -o "$out/layout-sls"
fi

normalise() {
  case "$1" in
    *.json)
      jq -S 'walk(if type == "object" then with_entries(select(.key | test("seconds|time|timings|date|_s$") | not)) else . end)' "$1" |
        sed "s#$out#OUT#g" ;;
    *.html | *.log | *.md | *.txt)
      sed -E -e "s#$out#OUT#g" -e 's/[0-9.]+ ?(s|ms)\b/T s/g' -e 's#(<td>ran</td><td class="num">)[^<]*#\1T#g' "$1" ;;
    # OCCT numbers the style entities (colours) in a different order from run to run: compare the
    # lines as a set, entity numbers left out; the geometry's numbers are all still compared.
    *.step | *.stp)
      sed -E -e "s#$out#OUT#g" -e "s/'[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9:]+'/'DATE'/g" -e 's/#[0-9]+/#/g' "$1" | LC_ALL=C sort ;;
    # A 3MF is a zip: compare what is inside, without the random UUIDs lib3mf gives objects.
    *.3mf) unzip -p "$1" | sed -E 's/UUID="[0-9a-f-]+"/UUID=""/g' ;;
    *) sed "s#$out#OUT#g" "$1" ;;
  esac
}
cd "$out"
find . -type f ! -name stderr.log | LC_ALL=C sort | while read -r f; do
  printf '%s  %s\n' "$(normalise "$f" | sha256sum | cut -d' ' -f1)" "$f"
done
