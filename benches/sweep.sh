#!/usr/bin/env bash
# The sweep benchmark: benches/sweep_1000.ron over scenes/jeep_wj_45rfe_1_2_closed_loop.ron with 1
# and 2 jobs, RUNS times each (default 3); prints each run's wall time and peak resident memory and
# the medians, and the speed-up of 2 jobs over 1. Needs GNU time (/usr/bin/time).
# Usage: benches/sweep.sh [RUNS] [SPEC]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
spec=${2:-benches/sweep_1000.ron}
cargo build --release --quiet
bin=target/release/shiftlab
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
declare -A median
for jobs in 1 2; do
    times=()
    for ((i = 1; i <= runs; i++)); do
        /usr/bin/time -f "%e %M" -o "$out/time" "$bin" sweep scenes/jeep_wj_45rfe_1_2_closed_loop.ron \
            --spec "$spec" --jobs "$jobs" --out "$out/sweep" --no-plots >/dev/null 2>&1
        read -r wall rss <"$out/time"
        rows=$(($(wc -l <"$out/sweep/results.csv") - 1))
        echo "jobs $jobs run $i: $wall s wall, $rss KB peak RSS, $rows rows"
        times+=("$wall")
    done
    median[$jobs]=$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}')
    echo "jobs $jobs: median ${median[$jobs]} s"
done
awk -v a="${median[1]}" -v b="${median[2]}" 'BEGIN {printf "speed-up 1 -> 2 jobs: %.2fx\n", a / b}'
