#!/usr/bin/env bash
# Compares two output folders of `umbrella-fab run` file by file, for refactorings that must not
# change any output ("move, don't rewrite"): run the same command with the old and the new build
# (OMP_NUM_THREADS=1, for the same summation order), then
#   scripts/compare-run-outputs.sh out-before/ out-after/
# Every file must be byte-identical, except what differs between two runs of the same build:
# measured times (JSON keys named *time*, *seconds*, *_s; the stage table and the optimisation's
# solve time in report.html), the output folder's own path, the STEP header's time stamp and the
# order in which OpenCASCADE numbers the colour assignments, and the random UUIDs lib3mf gives the
# objects of a 3MF. Exit code 0 when the folders agree, 1 otherwise (the files are listed).
set -euo pipefail
a=$(realpath "${1:?usage: compare-run-outputs.sh DIR_A DIR_B}")
b=$(realpath "${2:?usage: compare-run-outputs.sh DIR_A DIR_B}")
for tool in jq unzip; do command -v $tool >/dev/null || { echo "compare-run-outputs.sh needs $tool" >&2; exit 2; }; done
normal() {  # FILE ROOT: the file as compared
  case $1 in
    *.json) sed "s#$2#OUT#g" "$1" | jq -S 'walk(if type == "object" then with_entries(if (.key | test("time|seconds|_s$")) then .value = "T" else . end) else . end)' ;;
    *.html) sed -E -e 's#(<tr><td>[a-z]+</td><td>[^<]*</td><td[^>]*>)[0-9.e+-]+(</td></tr>)#\1T\2#g' \
                -e 's#(equilibrium solves, )[0-9.e+-]+ s#\1T s#g' -e "s#$2#OUT#g" "$1" ;;
    *.step) # the geometry as written; the colour assignments as a set of lines without their numbers
      grep -v "^FILE_NAME(" "$1" | awk '/MECHANICAL_DESIGN_GEOMETRIC_PRESENTATION_REPRESENTATION|STYLED_ITEM/ { tail = 1 } !tail { print }'
      awk '/MECHANICAL_DESIGN_GEOMETRIC_PRESENTATION_REPRESENTATION|STYLED_ITEM/ { tail = 1 } tail { print }' "$1" | sed -E 's/#[0-9]+/#/g' | sort ;;
    *.3mf) unzip -p "$1" | sed -E 's/p:UUID="[^"]*"/p:UUID=""/g' ;;
    *) cat "$1" ;;
  esac
}
status=0
files=$( (cd "$a" && find . -type f; cd "$b" && find . -type f) | sort -u)
for f in $files; do
  if [ ! -f "$a/$f" ] || [ ! -f "$b/$f" ]; then
    echo "only in one folder: $f"
    status=1
  elif ! cmp -s "$a/$f" "$b/$f" && ! cmp -s <(normal "$a/$f" "$a") <(normal "$b/$f" "$b"); then
    echo "differs: $f"
    status=1
  fi
done
[ $status = 0 ] && echo "identical (times, paths, STEP colour order and 3MF UUIDs aside): $(echo "$files" | wc -l) files"
exit $status
