#!/usr/bin/env python3
"""Paired whole-process timing of `shiftlab run SCENE --no-plots` for two binaries: the runs
alternate (A B, B A, A B, ...) so that a change in the machine's load falls on both alike. Each
run is started with posix_spawn and timed from the spawn to the wait (wall clock), with its CPU
time (user + system) from the child's rusage.

Usage: bench_run.py BASELINE_BINARY NEW_BINARY [SCENE] [RUNS]
Prints each binary's median wall and CPU time (ms) and the ratios of the medians.
"""
import os, statistics, sys, tempfile, time

base, new = sys.argv[1], sys.argv[2]
scene = sys.argv[3] if len(sys.argv) > 3 else 'scenes/jeep_wj_45rfe_1_2.ron'
runs = int(sys.argv[4]) if len(sys.argv) > 4 else 100
out = tempfile.mkdtemp()
devnull = os.open(os.devnull, os.O_WRONLY)


def once(binary, folder):
    args = [binary, 'run', scene, '--out', folder, '--no-plots']
    start = time.perf_counter()
    pid = os.posix_spawn(binary, args, os.environ,
                         file_actions=[(os.POSIX_SPAWN_DUP2, devnull, 1)])
    _, status, usage = os.wait4(pid, 0)
    wall = (time.perf_counter() - start) * 1e3
    if status != 0:
        sys.exit(f'{binary} failed')
    return wall, (usage.ru_utime + usage.ru_stime) * 1e3


folders = {base: f'{out}/base', new: f'{out}/new'}
for b in (base, new):  # warm the page cache
    once(b, folders[b])
wall = {base: [], new: []}
cpu = {base: [], new: []}
for i in range(runs):
    for b in ((base, new) if i % 2 == 0 else (new, base)):
        w, c = once(b, folders[b])
        wall[b].append(w)
        cpu[b].append(c)
for b in (base, new):
    q = statistics.quantiles(wall[b], n=4)
    print(f'{b}: wall median {statistics.median(wall[b]):.2f} ms (quartiles {q[0]:.2f}..{q[2]:.2f}), '
          f'CPU median {statistics.median(cpu[b]):.2f} ms, {runs} runs')
m = statistics.median
print(f'ratio baseline/new: wall {m(wall[base]) / m(wall[new]):.2f}, CPU {m(cpu[base]) / m(cpu[new]):.2f}')
