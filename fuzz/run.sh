#!/usr/bin/env bash
# Fuzzes the scene loader (or the sweep-spec reader) for a fixed number of executions (default
# 20000), its corpus seeded from the bundled scenes (or sweep specs).
# Needs nightly and cargo-fuzz: rustup toolchain install nightly; cargo install cargo-fuzz.
#   fuzz/run.sh                        # 20000 executions of scene_loader
#   fuzz/run.sh 1000000                # more
#   fuzz/run.sh 100000 spec_loader     # the sweep-spec reader
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-20000}"
target="${2:-scene_loader}"
corpus=fuzz/corpus/$target
mkdir -p "$corpus"
case "$target" in
  scene_loader) cp scenes/*.ron plugins/*/scenes/*.ron "$corpus/" ;;
  spec_loader) cp tuning/*.ron calibration/load_cases.ron calibration/validation.ron \
                  benches/*.ron plugins/*/tuning/*.ron "$corpus/" ;;
  *) echo "unknown target $target (scene_loader or spec_loader)" >&2; exit 2 ;;
esac
# -max_len: the largest bundled scene is under 16 kB; -timeout: a run of one input may take 10 s
# at most (a hang is reported as a crash); -rss_limit_mb: more memory is a crash too.
cargo +nightly fuzz run "$target" "$corpus" -- \
    -runs="$runs" -max_len=32768 -timeout=10 -rss_limit_mb=2048
