#!/usr/bin/env bash
# Every shipped problem through every command, and a set of bad inputs, with each run's
# stdout, stderr, exit code and written files kept under OUT_DIR, so that two builds can be
# compared byte for byte: a restructuring that must not change any output is checked by
#   scripts/outputs.sh OLD_BINARY /tmp/before && scripts/outputs.sh NEW_BINARY /tmp/after
#   diff -r /tmp/before /tmp/after
# Runs take place inside OUT_DIR (with problems/ linked in), so messages name the same
# relative paths in every run. A run is cut off after LIMIT seconds (default 120), and
# the cut is recorded, so a hang shows as a difference too.
set -uo pipefail
bin=$(realpath "${1:?usage: outputs.sh BINARY OUT_DIR}")
out=${2:?usage: outputs.sh BINARY OUT_DIR}
limit=${LIMIT:-120}
repo=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$out"
mkdir -p "$out/runs" "$out/files"
out=$(realpath "$out")
cd "$out"
ln -s "$repo/problems" problems

# run NAME ARGS...: one run of the binary; its outputs as runs/NAME.{out,err,code}.
run() {
  local name=$1
  shift
  timeout "$limit" "$bin" "$@" >"runs/$name.out" 2>"runs/$name.err" </dev/null
  local code=$?
  [ "$code" = 124 ] && code="timeout after ${limit}s"
  echo "$code" >"runs/$name.code"
}

for file in problems/*.toml; do
  p=$(basename "$file" .toml)
  run "$p.check" check "$file"
  run "$p.simulate" simulate "$file"
  run "$p.simulate-json" simulate "$file" --format json
  run "$p.simulate-csv" simulate "$file" --format csv
  run "$p.min-damping" min-damping "$file"
  run "$p.min-damping-json" min-damping "$file" --format json
  run "$p.design" design "$file"
  run "$p.design-json" design "$file" --format json
  run "$p.compare" compare "$file"
  run "$p.compare-json" compare "$file" --format json
  run "$p.safe-region" safe-region "$file"
  run "$p.safe-region-json" safe-region "$file" --format json
  run "$p.safe-region-out" safe-region "$file" --out "files/$p.safe-region"
  run "$p.sweep" sweep "$file"
  run "$p.sweep-json" sweep "$file" --format json
  run "$p.sweep-out" sweep "$file" --out "files/$p.sweep" --plot
  run "$p.report" report "$file" --out "files/$p.report"
  run "$p.identify" identify "$file"
  run "$p.identify-json" identify "$file" --format json
  run "$p.identify-out" identify "$file" --out "files/$p.identify" --then min-damping
done

# Simulate's series and plot, a sweep in shards and their merge.
run series simulate problems/seed-sample.toml --series files/series.csv --plot files/series.svg
run shard-1 sweep problems/seed-sweep.toml --shard 1/2 --out files/shards
run shard-2 sweep problems/seed-sweep.toml --shard 2/2 --out files/shards
run merge merge files/shards --out files/merged
run safe-region-x safe-region problems/safe-region.toml --x system.damping_ratio --format json
run safe-region-xy safe-region problems/safe-region.toml --x system.damping_ratio --y system.velocity --out files/xy

# Bad inputs: where each value came from must be named the same way.
run bad-set-mass simulate problems/seed-sample.toml --set system.mass=-1
run bad-set-syntax simulate problems/seed-sample.toml --set system.mass
run bad-set-unknown simulate problems/seed-sample.toml --set system.massy=1
run bad-margin min-damping problems/min-damping.toml --margin 2
run bad-margin-design design problems/design-slideway.toml --margin -1
run bad-threads sweep problems/seed-sweep.toml --threads 0
run bad-shard sweep problems/seed-sweep.toml --shard 3/2 --out files/bad-shard
run bad-samples report problems/guideline-report.toml --set report.samples=5 --out files/bad-report
run bad-same-axes safe-region problems/safe-region.toml --x system.damping_ratio --y system.damping_ratio
run bad-axis safe-region problems/safe-region.toml --x system.nothing
run bad-missing simulate problems/no-such-file.toml
run bad-check-many check problems/seed-sample.toml --set system.mass=-1 --set friction.mu=-2 --set report.samples=3
run bad-design-budget design problems/design-slideway.toml --set design.budget=-1
run bad-sweep-count sweep problems/seed-sweep.toml --set sweep.x.count=0
run bad-models compare problems/compare-models.toml --set friction.model=nothing
run bad-identify identify problems/identify-rig.toml --set measurement.noise=-1
run bad-merge merge files/no-such-dir --out files/bad-merge
run bad-huge simulate /dev/zero
run bad-plot-dir simulate problems/seed-sample.toml --plot files
run bad-plot-input simulate problems/seed-sample.toml --series problems/seed-sample.toml
echo 'not a directory' >files/a-file
run bad-out-file safe-region problems/safe-region.toml --out files/a-file
run bad-x-duration safe-region problems/safe-region.toml --x simulation.duration
run bad-file-axes check problems/safe-region.toml --set safe_region.x=system.damping_ratio --set safe_region.y=system.damping_ratio

rm problems
# A file's bytes and its name: the same list for the same outputs.
find files -type f | LC_ALL=C sort >files.list
