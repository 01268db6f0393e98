#!/usr/bin/env bash
# Regenerates every report under reports/ from the shipped problems.
# (reports/BENCHMARKS.md comes from `cargo bench`; see that file.)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/stewart-opt
"$bin" workspace problems/standard_workspace.toml --quiet
"$bin" sweep problems/standard_sweeps.toml --quiet
"$bin" workspace problems/standard_box10.toml --quiet
"$bin" accuracy problems/tolerances.toml --quiet
"$bin" select-poses problems/fau.toml --count 30 --quiet
"$bin" design problems/max_volume.toml --quiet
"$bin" design problems/max_gci.toml --quiet
"$bin" design problems/task_box.toml --quiet
"$bin" simulate-calibration problems/calibration.toml --quiet
"$bin" simulate-calibration problems/table_c1.toml --quiet
"$bin" identify problems/fau.toml problems/calibration_case2/measurements.csv --truth problems/calibration_case2/truth.toml --out reports/fau_calibration --quiet
"$bin" observe problems/fau.toml --poses problems/calibration_case2/poses.csv --model accurate --free 'leg*.*' --out reports/fau_calibration --quiet
