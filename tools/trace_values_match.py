#!/usr/bin/env python3
"""Checks that a new trace.csv holds the same numbers as an older one, column by column.

Usage: trace_values_match.py OLD_TRACE NEW_TRACE

Columns are matched by name. A name the old trace has twice (format 1 wrote `vehicle_speed_m_s`
for the body's speed and again for the vehicle sensor) is matched in order with the new trace's
`name`, `name_2`, ...; a duplicate the new trace dropped must equal the first occurrence. Every
value must be the same double (bit for bit, NaN equal to NaN); only its spelling may differ
(`0` against `0.0`, `1e-7` against `0.0000001`). Exit status 1 on any difference.
"""
import csv, math, struct, sys


def bits(text):
    return struct.pack('<d', float(text))


def same(a, b):
    x, y = float(a), float(b)
    return (math.isnan(x) and math.isnan(y)) or bits(a) == bits(b)


def main(old_path, new_path):
    old = list(csv.reader(open(old_path)))
    new = list(csv.reader(open(new_path)))
    if len(old) != len(new):
        print(f'DIFF rows: {len(old) - 1} against {len(new) - 1}')
        return 1
    new_index = {name: i for i, name in enumerate(new[0])}
    if len(new_index) != len(new[0]):
        print('DIFF the new trace has duplicate column names')
        return 1
    seen = {}
    pairs = []  # (old column, new column or first old column of that name)
    for i, name in enumerate(old[0]):
        k = seen.get(name, 0) + 1
        seen[name] = k
        target = name if k == 1 else f'{name}_{k}'
        if target in new_index:
            pairs.append((i, ('new', new_index[target]), name))
        else:
            first = old[0].index(name)
            pairs.append((i, ('old', first), name + ' (dropped duplicate)'))
    bad = 0
    for i, (kind, j), name in pairs:
        for r in range(1, len(old)):
            a = old[r][i]
            b = new[r][j] if kind == 'new' else old[r][j]
            if name == 'phase' or i == 1:
                ok = a == b
            else:
                ok = same(a, b)
            if not ok:
                print(f'DIFF {name} row {r}: {a} against {b}')
                bad += 1
                break
    extra = set(new[0]) - {new[0][j] for _, (kind, j), _ in pairs if kind == 'new'}
    if extra:
        print(f'new columns: {sorted(extra)}')
    print(f'{"same" if not bad else "DIFF"} values: {len(pairs)} columns x {len(old) - 1} rows')
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1], sys.argv[2]))
