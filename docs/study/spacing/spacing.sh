#!/usr/bin/env bash
# The dome's stiffness against the spacing factor (issue 21), both ways of getting a deployed
# state at factor F:
#   from-rest  deploy the design from its rest state with --spacing-factor F (our default);
#   from-5     the authors' procedure: deploy at factor 5, then change the factor and re-solve
#              from that state (deploy --from ... --spacing-factor F).
# Every state is analysed under the scene it was deployed with (recorded in deployed.json).
# Usage: docs/study/spacing/spacing.sh BUILD/cli/umbrella-fab OUT_DIR  (writes OUT_DIR/spacing.csv)
set -euo pipefail
cli=$1
out=$2
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
"$cli" -q import-reference "$here/../../../data/reference/hemisphere_5t.json.gz" -o "$out/dome.json"
"$cli" -q deploy "$out/dome.json" -o "$out/from-rest-5.json" --report "$out/from-rest-5-report.json"
row() {  # procedure factor state report
  "$cli" -q analyze "$3" --modes 4 --report "$out/$1-$2-analysis.json"
  jq -r --arg p "$1" --arg f "$2" --slurpfile d "$4" '
    . as $a | [.stiffness.eigenvalues, .stiffness.rigid] | transpose as $m
    | ($m | map(select(.[1] | not)) | map(.[0])) as $nr
    | ($m | map(select(.[1])) | map(.[0] | fabs) | max) as $rigid
    | [$p, $f, $nr[0], $nr[1], $nr[2], $nr[3], $a.stiffness.rigid_modes, $rigid, $a.equilibrium.gradient_norm,
       $d[0].newton_iterations, $d[0].deviation.max_rel] | @csv' "$out/$1-$2-analysis.json"
}
{
  echo "# units: eigenvalues in model units (H v = lambda M v, no attraction); deviation_max_rel: fraction of the target diagonal"
  echo "procedure,spacing_factor,lambda1,lambda2,lambda3,lambda4,rigid_modes,max_abs_rigid_lambda,gradient_norm,newton_iterations,deviation_max_rel"
  for f in 2 5 10; do
    if [ "$f" != 5 ]; then
      "$cli" -q deploy "$out/dome.json" -o "$out/from-rest-$f.json" --spacing-factor "$f" \
        --report "$out/from-rest-$f-report.json"
    fi
    row from-rest "$f" "$out/from-rest-$f.json" "$out/from-rest-$f-report.json"
  done
  for f in 2 10; do
    "$cli" -q deploy --from "$out/from-rest-5.json" -o "$out/from-5-$f.json" --spacing-factor "$f" \
      --report "$out/from-5-$f-report.json"
    row from-5 "$f" "$out/from-5-$f.json" "$out/from-5-$f-report.json"
  done
} > "$out/spacing.csv"
cat "$out/spacing.csv"
