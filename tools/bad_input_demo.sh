#!/usr/bin/env bash
# Runs the bad-input classes of the reliability round (docs/bad_input.md) against a shiftlab
# binary and prints, per case, its exit status, wall time and first message line. Run it with an
# old binary and a new one to see before and after.
# Usage: tools/bad_input_demo.sh [SHIFTLAB_BINARY] (default ./target/release/shiftlab)
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=$(realpath "${1:-$root/target/release/shiftlab}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
S=$root/scenes/jeep_wj_45rfe_1_2.ron
sub() { python3 -c 'import sys; s=open(sys.argv[1]).read(); print(s.replace(sys.argv[2], sys.argv[3], 1), end="")' "$@"; }

# Inputs: small edits of the default scene, and sweep specs.
python3 -c "print('Scene(name: \"deep\", solver: ' + '('*50000)" > deep.ron
P='(path: "road.grade_rad", values: Range(from: 0.0, to: 0.05, steps: 0))'
G='(path: "road.grade_rad", values: Range(from: 0.0, to: 0.05, steps: 65536))'
echo "(name: \"lhs\", sampling: LatinHypercube(count: 5000000000, seed: 1), parameters: [$P])" > lhs.ron
echo "(name: \"rnd\", sampling: Random(count: 1000000000000, seed: 1), parameters: [$P])" > rnd.ron
echo "(name: \"grid\", parameters: [$G, $G, $G, $G])" > grid.ron
echo '(name: "nan", parameters: [(path: "road.grade_rad", values: List([0.0, NaN, inf]))])' > nan.ron
echo '(name: "fail", set: [(path: "solver.duration_s", value: 0.2)], parameters: [(path: "members[0].inertia_kgm2", values: List([-1.0, -2.0]))])' > fail.ron
sub "$S" "duration_s: 6.0" "duration_s: 100000.0, max_steps: 1000000000000" > long.ron
sub "$S" "duration_s: 6.0" "duration_s: 0.0004" > short.ron
sub "$S" "method: Implicit, duration_s: 6.0, tick_s: 0.001, rtol: 1e-6, atol: 1e-6" \
    "method: Explicit, duration_s: 6.0, tick_s: 0.001, rtol: 0.09, atol: 0.9" > loose.ron
sub "$S" '(name: "wheel", inertia_kgm2: 10.0),' \
    '(name: "wheel", inertia_kgm2: 10.0), (name: "parked", inertia_kgm2: 0.1, speed_rpm: 700),' \
    | sub /dev/stdin 'Gear(name: "final_drive"' 'Ground(name: "park_lock", member: "parked"), Gear(name: "final_drive"' > grounded.ron
sub "$S" "dead_time_s: 0.05" "dead_time_s: 10.0" > dead.ron
sub "$S" 'name: "jeep_wj_45rfe_1_2"' 'name: "../../escaped_x"' > escape.ron
T=$root/scenes/jeep_wj_45rfe_1_2_scheduled.ron
sub "$T" "../calibration/gain_table.ron" "/etc/passwd" > passwd.ron
sub "$T" "../calibration/gain_table.ron" "fifo.ron" > fifo_scene.ron
mkfifo fifo.ron

row() {
    local name=$1 limit=$2; shift 2
    local t0 t1 rc msg
    t0=$(date +%s.%N)
    timeout "$limit" "$@" >last.out 2>last.err; rc=$?
    t1=$(date +%s.%N)
    msg=$(grep -h -m1 -iE 'error|fail|ok:|simulated|cases' last.err last.out | head -1 | cut -c1-140)
    printf '%-22s exit %-3s %6.2f s  %s\n' "$name" "$rc" "$(echo "$t1 - $t0" | bc)" "$msg"
}
row deep_nesting 60 "$bin" check deep.ron
row lhs_5e9 60 "$bin" sweep "$S" --spec lhs.ron --out o/lhs
row random_1e12 60 "$bin" sweep "$S" --spec rnd.ron --out o/rnd
row grid_2^64 60 "$bin" sweep "$S" --spec grid.ron --out o/grid
row check_1e8_ticks 60 "$bin" check long.ron
row energy_residual 60 "$bin" run loose.ron --out o/loose --no-plots
row duration_below_tick 60 "$bin" run short.ron --out o/short --no-plots
row grounded_start 60 "$bin" check grounded.ron
row sweep_all_fail 60 "$bin" sweep "$S" --spec fail.ron --out o/fail
row nan_in_spec 60 "$bin" sweep "$S" --spec nan.ron --out o/nan
row dead_time_10s 120 "$bin" run dead.ron --out o/dead --no-plots
row gain_table_passwd 60 "$bin" check passwd.ron
row gain_table_fifo 5 "$bin" check fifo_scene.ron
mkdir -p a/b && (cd a/b && row scene_name_escape 60 "$bin" run "$work/escape.ron" --no-plots)
echo "  folders made: $(cd "$work" && find . -maxdepth 4 -type d -name '*escaped_x' | tr '\n' ' ')"
row unwritable_out 60 "$bin" run "$S" --out /proc/shiftlab_x --no-plots
