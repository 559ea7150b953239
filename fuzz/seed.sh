#!/usr/bin/env bash
# Seeds the fuzz corpora from the shipped files: scenarios, vehicles, controllers, a resolved run
# and a trace.bin of a short run. Run from the repository root: fuzz/seed.sh
set -euo pipefail
cd "$(dirname "$0")/.."
c=fuzz/corpus
mkdir -p "$c/scenario_toml" "$c/vehicle_toml" "$c/controller_toml" "$c/resolved_run" "$c/trace_bin"
cp scenarios/*.toml "$c/scenario_toml/"
cp vehicles/*.toml "$c/vehicle_toml/"
cp controllers/*.toml "$c/controller_toml/"
cargo build --release -q -p supervisor
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
sed 's/^duration = 10.0/duration = 0.05/' scenarios/14dof_13ms.toml > scenarios/.fuzz_seed.toml
target/release/supervisor run scenarios/.fuzz_seed.toml --in-process --out "$tmp/run" >/dev/null
rm scenarios/.fuzz_seed.toml
cp "$tmp/run/trace.bin" "$c/trace_bin/14dof_13ms_0.05s.bin"
echo "seeded $(find "$c" -type f | wc -l) files under $c"
