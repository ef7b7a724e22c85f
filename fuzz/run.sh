#!/usr/bin/env bash
# Fuzzes the scene loader for a fixed number of executions (default 20000), seeded from scenes/.
# Needs nightly and cargo-fuzz: rustup toolchain install nightly; cargo install cargo-fuzz.
#   fuzz/run.sh            # 20000 executions
#   fuzz/run.sh 1000000    # more
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-20000}"
corpus=fuzz/corpus/scene_loader
mkdir -p "$corpus"
cp scenes/*.ron "$corpus/"
# -max_len: the largest bundled scene is under 16 kB; -timeout: a run of one input may take 10 s
# at most (a hang is reported as a crash).
cargo +nightly fuzz run scene_loader "$corpus" -- \
    -runs="$runs" -max_len=32768 -timeout=10 -rss_limit_mb=2048
