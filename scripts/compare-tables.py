#!/usr/bin/env python3
"""Compare two archsim sweep/chain tables point by point.

Usage: scripts/compare-tables.py OLD.csv NEW.csv [--list]

Rows are matched by their parameter columns (every column whose name starts with
"params.", plus `step`, `direction` and `pass` where the table has them, so chain and
cusp tables match step by step); a point present in only one table is reported and left out of the rest.
For each matched point it compares the stop reason (`stop_reason`), the beat class
(`beat_class`), and, for points that stopped `periodic` in both tables, the relative
change (new - old) / |old| of `period_tau_d`, `vsl_per_beat_L` and `wavenumber_per_L`.

Prints: the number of matched points, how many changed stop reason and how many
changed class (each such point listed with old -> new), the stop-reason transitions,
and, for the points periodic in both, the distribution of |relative change| per
metric (median, 90th percentile, max, and the counts above 1 %, 5 % and 10 %), with
the point of the largest change. With --list every periodic-in-both point is
printed with its three relative changes.

Expected outcome: comparing a table with itself prints 0 changed and all
relative changes 0.
"""
import csv
import math
import sys

METRICS = ("period_tau_d", "vsl_per_beat_L", "wavenumber_per_L")


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no rows")
    cols = list(rows[0].keys())
    keys = [c for c in cols if c.startswith("params.")]
    if not keys:
        sys.exit(f"{path}: no params.* column")
    keys += [c for c in ("step", "direction", "pass") if c in cols]
    if "beat_class" not in cols:
        if "class" not in cols:
            sys.exit(f"{path}: no beat_class or class column")
        for r in rows:
            r["beat_class"] = r["class"]
    table = {}
    for r in rows:
        k = tuple(float(r[c]) if c.startswith("params.") else r[c] for c in keys)
        if k in table:
            sys.exit(f"{path}: duplicate point {dict(zip(keys, k))}")
        table[k] = r
    return keys, table


def num(s):
    try:
        v = float(s)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def fmt_point(keys, k):
    return "(" + ", ".join(f"{c[len('params.'):]}={v:g}" if c.startswith("params.")
                           else f"{c}={v}" for c, v in zip(keys, k)) + ")"


def quantile(xs, q):
    xs = sorted(xs)
    if not xs:
        return float("nan")
    i = q * (len(xs) - 1)
    lo = math.floor(i)
    hi = math.ceil(i)
    return xs[lo] + (xs[hi] - xs[lo]) * (i - lo)


def distribution(keys, a, b, points):
    rel = {m: [] for m in METRICS}
    for k in points:
        for m in METRICS:
            va, vb = num(a[k][m]), num(b[k][m])
            if va is None or vb is None or va == 0:
                continue
            rel[m].append(((vb - va) / abs(va), k))
    for m in METRICS:
        xs = [abs(r) for r, _ in rel[m]]
        if not xs:
            print(f"  {m}: no values")
            continue
        worst = max(rel[m], key=lambda t: abs(t[0]))
        print(f"  {m}: n {len(xs)}, |rel| median {quantile(xs, 0.5):.2e}, "
              f"p90 {quantile(xs, 0.9):.2e}, max {abs(worst[0]):.2e} "
              f"(signed {worst[0]:+.2e} at {fmt_point(keys, worst[1])}); "
              f"> 1 %: {sum(x > 0.01 for x in xs)}, > 5 %: {sum(x > 0.05 for x in xs)}, "
              f"> 10 %: {sum(x > 0.10 for x in xs)}")


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    show_list = "--list" in argv
    if len(args) != 2:
        sys.exit(__doc__)
    keys_a, a = read(args[0])
    keys_b, b = read(args[1])
    if keys_a != keys_b:
        sys.exit(f"parameter columns differ: {keys_a} against {keys_b}")
    keys = keys_a
    common = sorted(set(a) & set(b))
    only_a = sorted(set(a) - set(b))
    only_b = sorted(set(b) - set(a))
    print(f"points: {len(common)} in both; {len(only_a)} only in {args[0]}; "
          f"{len(only_b)} only in {args[1]}")
    for k in only_a:
        print(f"  only old: {fmt_point(keys, k)}")
    for k in only_b:
        print(f"  only new: {fmt_point(keys, k)}")

    stop_changed = [k for k in common if a[k]["stop_reason"] != b[k]["stop_reason"]]
    class_changed = [k for k in common if a[k]["beat_class"] != b[k]["beat_class"]]
    either = sorted(set(stop_changed) | set(class_changed))
    print(f"stop reason changed: {len(stop_changed)}; class changed: {len(class_changed)}; "
          f"either: {len(either)}")
    for k in either:
        ra, rb = a[k], b[k]
        print(f"  {fmt_point(keys, k)}: {ra['stop_reason']}/{ra['beat_class']} -> "
              f"{rb['stop_reason']}/{rb['beat_class']}")
    trans = {}
    for k in common:
        t = (a[k]["stop_reason"], b[k]["stop_reason"])
        trans[t] = trans.get(t, 0) + 1
    print("stop reason old -> new (count):")
    for (sa, sb), n in sorted(trans.items()):
        print(f"  {sa} -> {sb}: {n}")

    both = [k for k in common
            if a[k]["stop_reason"] == "periodic" and b[k]["stop_reason"] == "periodic"]
    print(f"periodic in both: {len(both)}")
    distribution(keys, a, b, both)
    tend = [k for k in common
            if a[k]["stop_reason"] == "t_end" and b[k]["stop_reason"] == "t_end"]
    print(f"t_end in both (metrics of the last beats, provisional): {len(tend)}")
    distribution(keys, a, b, tend)
    if show_list:
        print("per point (periodic in both): " + ", ".join(METRICS))
        for k in both:
            vals = []
            for m in METRICS:
                va, vb = num(a[k][m]), num(b[k][m])
                vals.append("nan" if va in (None, 0) or vb is None
                            else f"{(vb - va) / abs(va):+.2e}")
            print(f"  {fmt_point(keys, k)}: " + " ".join(vals))


if __name__ == "__main__":
    main(sys.argv[1:])
