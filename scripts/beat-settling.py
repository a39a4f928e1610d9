#!/usr/bin/env python3
"""How each run settled, beat by beat, from metrics.per_beat (docs/metrics.md section 3.3).

Usage:
  scripts/beat-settling.py [--last K] DB.db [DB.db ...]    every result row of archsim databases
  scripts/beat-settling.py [--last K] RESULT.json [...]    result files of `archsim run --out`

One line per result: M, kappa_c, stop reason, complete beats, the last period (tau_d), and over
the last K beat-to-beat comparisons (default 10) the median and largest shape residual (rad), the
largest period change, the median rotation per beat (rad) and the median chord per beat (L).
Rows without a per-beat series (no complete beat, or stored before it existed) print their stop
reason and beats only. Standard library only; reads, never writes.
"""
import json
import math
import sqlite3
import statistics
import sys


def rows_of(path):
    """(scene dict, metrics dict) of every result in a database or a result JSON file."""
    if path.endswith(".json"):
        r = json.load(open(path))
        yield r["scene"], r.get("metrics") or {}
        return
    db = sqlite3.connect("file:%s?mode=ro" % path, uri=True)
    for scene, metrics in db.execute("SELECT scene, metrics FROM results ORDER BY M, kappa_c"):
        yield json.loads(scene), json.loads(metrics) if metrics else {}
    db.close()


def stats(metrics, last):
    pb = metrics.get("per_beat")
    if not pb or len(pb["t"]) < 2:
        return None
    pick = lambda name: [x for x in pb[name][-last:] if x is not None]
    res, pc = pick("residual"), pick("period_change")
    if not res:
        return None
    chord = [math.hypot(x, y) for x, y in zip(pb["dx"][-last:], pb["dy"][-last:])]
    return (pb["period"][-1], statistics.median(res), max(res), max(pc),
            statistics.median(pick("rotation")), statistics.median(chord))


def main(argv):
    last, paths = 10, []
    it = iter(argv)
    for a in it:
        if a == "--last":
            last = int(next(it))
        elif a.startswith("-"):
            sys.exit(__doc__)
        else:
            paths.append(a)
    if not paths or last < 1:
        sys.exit(__doc__)
    print("%7s %7s %-12s %5s %8s %9s %9s %8s %9s %8s" % (
        "M", "kappa_c", "stop", "beats", "T", "res_med", "res_max", "dT/T", "rot/beat", "chord"))
    for path in paths:
        for scene, m in rows_of(path):
            p = scene.get("params", {})
            head = "%7g %7g %-12s %5d" % (p.get("M", float("nan")), p.get("kappa_c", float("nan")),
                                           m.get("stop_reason", "?"), m.get("beats_simulated", 0))
            s = stats(m, last)
            print(head if s is None else head + " %8.3f %9.4f %9.4f %8.4f %+9.4f %8.5f" % s)


if __name__ == "__main__":
    main(sys.argv[1:])
