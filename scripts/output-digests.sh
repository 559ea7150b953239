#!/usr/bin/env bash
# The outputs the project promises not to change by accident, as SHA-256 digests.
#
#   scripts/output-digests.sh record   # write docs/output-digests.sha256
#   scripts/output-digests.sh check    # recompute and compare with it (exit 1 on any difference)
#
# What is digested: trace.csv, summary.json and trace.bin of the eight thesis cases and the three
# open-loop model checks, run in one process and as three processes (both must give the same
# bytes), and every file `supervisor results` writes. Wall-clock figures are not deterministic
# and are left out: timing.json, compare.csv's `wall_us_per_step` column and results.md's
# "wall time per step" column. A release build takes about two minutes, the runs about 40 s.
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-check}"
digests=docs/output-digests.sha256

# PROFILE=dev checks with the test build's binary (CI: the same bits as a release build, the
# models' arithmetic being the same IEEE operations at every optimisation level; one build less).
profile="${PROFILE:-release}"
if [ "$profile" = release ]; then
  cargo build --release -q -p supervisor
  bin=target/release/supervisor
else
  cargo build -q -p supervisor
  bin=target/debug/supervisor
fi
tmp="$(mktemp -d)"
sums="$(mktemp)"
trap 'rm -rf "$tmp" "$sums"' EXIT

cases="3dof_16ms 3dof_20ms 3dof_20ms_rear_right_traction_loss 3dof_20ms_right_grip_loss
14dof_13ms 14dof_20ms 14dof_20ms_right_grip_loss 14dof_20ms_combined_fault
lane_change_14dof_15ms lane_change_3dof_20ms lane_change_linear14_22ms"

for c in $cases; do
  "$bin" run "scenarios/$c.toml" --in-process --out "$tmp/in_process/$c" >/dev/null
  "$bin" run "scenarios/$c.toml" --out "$tmp/three_processes/$c" >/dev/null
done
"$bin" results --out "$tmp/results" >/dev/null 2>&1

# Drop the wall-time column: the last field of compare.csv, the last cell of results.md's rows
# in the table whose header has "wall time".
sed -i 's/,[^,]*$//' "$tmp/results/compare/compare.csv"
awk '
  /^\|/ && /wall time/ { wall = 1 }
  !/^\|/ { wall = 0 }
  { if (wall) sub(/ [^|]*\|$/, ""); print }
' "$tmp/results/results.md" > "$tmp/results.md" && mv "$tmp/results.md" "$tmp/results/results.md"

(cd "$tmp" && find . -type f ! -name timing.json | LC_ALL=C sort | xargs sha256sum) > "$sums"

# One process and three must agree file by file.
if ! diff <(grep ' ./in_process/' "$sums" | sed 's| ./in_process/| |') \
          <(grep ' ./three_processes/' "$sums" | sed 's| ./three_processes/| |') >/dev/null; then
  echo "three processes and one process differ:" >&2
  diff <(grep ' ./in_process/' "$sums" | sed 's| ./in_process/| |') \
       <(grep ' ./three_processes/' "$sums" | sed 's| ./three_processes/| |') >&2 || true
  exit 1
fi

case "$mode" in
  record)
    cp "$sums" "$digests"
    echo "wrote $(wc -l < "$digests") digests to $digests"
    ;;
  check)
    if diff "$digests" "$sums" > "$tmp/diff"; then
      echo "all $(wc -l < "$digests") outputs are byte-identical to $digests"
    else
      echo "outputs differ from $digests:" >&2
      cat "$tmp/diff" >&2
      exit 1
    fi
    ;;
  *) echo "usage: $0 record|check" >&2; exit 2 ;;
esac
