#!/usr/bin/env python3
"""Summaries of an `archsim sweep` table.csv for docs/phase-diagram.md.

Usage:
  scripts/phase-tables.py summary TABLE.csv
      Counts of stop reasons, of the classes of the points that did not end in
      self_contact, of failed points (status other than ok and self_contact), and the
      sum / median / max of wall_s.
  scripts/phase-tables.py coarse TABLE.csv
      The coarse-grid Markdown table: one row per (M, kappa_c), one column per (S, rho);
      per cell the class, wavenumber k, period T (tau_d), yaw (rad) and CASA VCL (um/s),
      and in brackets how a run that did not stop `periodic` stopped (with its beats).
      A self_contact cell prints `self_contact`.
  scripts/phase-tables.py steps TABLE.csv
      Per M (the map's rows): the penetrative kappa_c, and each step between neighbouring
      kappa_c from a penetrative to an activated cell (period, wavenumber, vsl per beat
      on both sides).
  scripts/phase-tables.py rho TABLE.csv
      Coarse grid: at each (S, M, kappa_c) where both rho beat (neither self_contact nor
      class none), the wavenumber at the smaller and at the larger rho, and how many pairs
      have the lower wavenumber at the larger rho.
  scripts/phase-tables.py S TABLE.csv
      Coarse grid: per (rho, M, S) the penetrative kappa_c and the number of self_contact
      cells.

Expected outcome: `coarse docs/phase-diagram-coarse.csv` prints, row for row, the coarse-grid
table of docs/phase-diagram.md (both are of the same model version).
"""
import csv
import statistics
import sys
from collections import Counter


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def g(x, digits=3):
    return f"{float(x):.{digits}g}"


def summary(rows):
    stops = Counter(r["stop_reason"] for r in rows)
    print(f"points: {len(rows)}")
    print("stops: " + ", ".join(f"{n} {s}" for s, n in stops.most_common()))
    bad = [r for r in rows if r["status"] not in ("ok", "self_contact")]
    print(f"failed (status not ok/self_contact): {len(bad)}")
    for r in bad:
        print(f"  {r['status']}: {r.get('error', '')}")
    rest = [r for r in rows if r["stop_reason"] != "self_contact"]
    cls = Counter(r["beat_class"] for r in rest)
    print(f"classes of the {len(rest)} not ending in self_contact: "
          + ", ".join(f"{n} {c}" for c, n in cls.most_common()))
    walls = [float(r["wall_s"]) for r in rows if r["wall_s"]]
    if walls:
        print(f"wall_s: sum {sum(walls):.0f}, median {statistics.median(walls):.1f}, "
              f"max {max(walls):.0f}")


def coarse(rows):
    combos = sorted({(float(r["params.S"]), float(r["params.rho"])) for r in rows})
    cells = {}
    for r in rows:
        k = (float(r["params.M"]), float(r["params.kappa_c"]),
             float(r["params.S"]), float(r["params.rho"]))
        cells[k] = r
    head = " | ".join(f"(𝓢, ρ) = ({s:g}, {rho:g})" for s, rho in combos)
    print(f"| M | κ_c | {head} |")
    print("|---|---|" + "---|" * len(combos))
    for m, kc in sorted({(k[0], k[1]) for k in cells}):
        out = []
        for s, rho in combos:
            r = cells.get((m, kc, s, rho))
            if r is None:
                out.append("—")
            elif r["stop_reason"] == "self_contact":
                out.append("self_contact")
            else:
                vcl = g(r["casa_vcl_um_per_s"]) if r["casa_vcl_um_per_s"] else "–"
                text = (f"{r['beat_class']}: k {g(r['wavenumber_per_L'])}, "
                        f"T {g(r['period_tau_d'])}, yaw {g(r['yaw_rad'], 2)}, VCL {vcl}")
                if r["stop_reason"] != "periodic":
                    text += f" ({r['stop_reason']}, {r['beats_simulated']} beats)"
                out.append(text)
        print(f"| {m:g} | {kc:g} | " + " | ".join(out) + " |")


def steps(rows):
    by_m = {}
    for r in rows:
        by_m.setdefault(float(r["params.M"]), []).append(r)
    for m in sorted(by_m):
        line = sorted(by_m[m], key=lambda r: float(r["params.kappa_c"]))
        pen = [f"{float(r['params.kappa_c']):g}" for r in line
               if r["beat_class"] == "penetrative" and r["stop_reason"] != "self_contact"]
        text = f"M {m:g}: penetrative at kappa_c [{', '.join(pen)}]"
        for a, b in zip(line, line[1:]):
            if (a["beat_class"] == "penetrative" and b["beat_class"] == "activated"
                    and a["stop_reason"] != "self_contact"
                    and b["stop_reason"] != "self_contact"):
                text += (f"; step {float(a['params.kappa_c']):g} -> "
                         f"{float(b['params.kappa_c']):g}: T {g(a['period_tau_d'])} -> "
                         f"{g(b['period_tau_d'])}, k {g(a['wavenumber_per_L'])} -> "
                         f"{g(b['wavenumber_per_L'])}, vsl {float(a['vsl_per_beat_L']):.3f} -> "
                         f"{float(b['vsl_per_beat_L']):.3f}, yaw {g(a['yaw_rad'], 2)} -> "
                         f"{g(b['yaw_rad'], 2)}")
        print(text)


def beats(r):
    return r["stop_reason"] != "self_contact" and r["beat_class"] != "none"


def rho_pairs(rows):
    cells = {(float(r["params.S"]), float(r["params.M"]), float(r["params.kappa_c"]),
              float(r["params.rho"])): r for r in rows}
    rhos = sorted({k[3] for k in cells})
    if len(rhos) != 2:
        sys.exit(f"rho: expected two values of params.rho, found {rhos}")
    lo, hi = rhos
    n = lower = 0
    for s, m, kc, rho in sorted(cells):
        if rho != lo or (s, m, kc, hi) not in cells:
            continue
        a, b = cells[(s, m, kc, lo)], cells[(s, m, kc, hi)]
        if not (beats(a) and beats(b)):
            continue
        ka, kb = float(a["wavenumber_per_L"]), float(b["wavenumber_per_L"])
        n += 1
        lower += kb < ka
        print(f"S {s:g}, M {m:g}, kappa_c {kc:g}: k {ka:.4g} -> {kb:.4g} "
              f"({(kb - ka) / ka * 100:+.1f} %), {a['beat_class']} -> {b['beat_class']}")
    print(f"pairs where both rho beat: {n}; lower wavenumber at rho {hi:g}: {lower}")


def s_ranges(rows):
    groups = {}
    for r in rows:
        k = (float(r["params.rho"]), float(r["params.M"]), float(r["params.S"]))
        groups.setdefault(k, []).append(r)
    for rho, m, s in sorted(groups):
        line = sorted(groups[(rho, m, s)], key=lambda r: float(r["params.kappa_c"]))
        pen = [f"{float(r['params.kappa_c']):g}" for r in line
               if r["beat_class"] == "penetrative" and r["stop_reason"] != "self_contact"]
        contact = sum(r["stop_reason"] == "self_contact" for r in line)
        print(f"rho {rho:g}, M {m:g}, S {s:g}: penetrative at kappa_c [{', '.join(pen)}]; "
              f"self_contact {contact} of {len(line)}")


def main(argv):
    commands = {"summary": summary, "coarse": coarse, "steps": steps, "rho": rho_pairs,
                "S": s_ranges}
    if len(argv) != 2 or argv[0] not in commands:
        sys.exit(__doc__)
    commands[argv[0]](read(argv[1]))


if __name__ == "__main__":
    main(sys.argv[1:])
