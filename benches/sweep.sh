#!/usr/bin/env bash
# The sweep benchmark: benches/sweep_1000.ron over scenes/jeep_wj_45rfe_1_2_closed_loop.ron with 1
# and 2 jobs, RUNS times each (default 3); prints each run's wall time and peak resident memory and
# the medians, and the speed-up of 2 jobs over 1. Needs GNU time (/usr/bin/time).
# With BASELINE=<a shiftlab binary>, each run of this tree's binary is paired with a run of the
# baseline right before it (the machine's load drifts; pairs see the same drift), and the ratio of
# the medians is printed.
# Usage: [BASELINE=path/to/shiftlab] benches/sweep.sh [RUNS] [SPEC]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
spec=${2:-benches/sweep_1000.ron}
cargo build --release --quiet
bins=(target/release/shiftlab)
if [ -n "${BASELINE:-}" ]; then bins=("$BASELINE" target/release/shiftlab); fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
declare -A median
for jobs in 1 2; do
    declare -A times=()
    for ((i = 1; i <= runs; i++)); do
        for b in "${!bins[@]}"; do
            bin=${bins[$b]}
            # A fresh folder each run: a sweep refuses a folder that holds another's journal.
            rm -rf "$out/sweep"
            /usr/bin/time -f "%e %M" -o "$out/time" "$bin" sweep scenes/jeep_wj_45rfe_1_2_closed_loop.ron \
                --spec "$spec" --jobs "$jobs" --out "$out/sweep" --no-plots >/dev/null 2>&1
            read -r wall rss <"$out/time"
            rows=$(($(wc -l <"$out/sweep/results.csv") - 1))
            echo "jobs $jobs run $i $bin: $wall s wall, $rss KB peak RSS, $rows rows"
            times[$b]="${times[$b]:-} $wall"
        done
    done
    for b in "${!bins[@]}"; do
        m=$(printf '%s\n' ${times[$b]} | sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}')
        median[$jobs,$b]=$m
        echo "jobs $jobs ${bins[$b]}: median $m s"
    done
    if [ ${#bins[@]} -eq 2 ]; then
        awk -v a="${median[$jobs,0]}" -v b="${median[$jobs,1]}" \
            'BEGIN {printf "jobs %s: this tree / baseline = %.3f\n", "'"$jobs"'", b / a}'
    fi
    unset times
done
last=$((${#bins[@]} - 1))
awk -v a="${median[1,$last]}" -v b="${median[2,$last]}" 'BEGIN {printf "speed-up 1 -> 2 jobs: %.2fx\n", a / b}'
