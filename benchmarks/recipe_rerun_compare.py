"""A rerun of part of the recipe study with today's code against the shipped records.

The study's records (data/recipe-study/grid/records, exported from the runs) name the code
they ran with. When the runner changes (e.g. the stop criterion), rerun a slice of the study
with the same state points (the same run ids), export it and compare:

    dustagg recipe-study spec global --families 0.122 --out fam.json
    mpirun -np 2 python -m dustagg.campaign.cli ensemble fam.json --root runs
    dustagg recipe-study export runs --out new_records
    dustagg recipe-study tables new_records --out new_tables
    python benchmarks/recipe_rerun_compare.py data/recipe-study/grid new_records new_tables

Prints, collision by collision (paired by run id), whether the stop, the number of steps and
the outcome (largest fragment fraction, fragments of >= 4 monomers, C_phi) changed, and then
the b-averaged table quantities of each (family, energy) of the rerun beside the shipped
ones, with the difference in units of the combined jackknife error.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

QUANTITIES = ("largest_fraction", "M_G", "N_f", "q", "f_pwl", "C_phi")


def collisions(folder: Path) -> dict:
    path = folder / "collisions.csv"
    return {r["run_id"]: r for r in csv.DictReader(open(path))}


def n_big(row) -> int:
    return sum(1 for s in row["fragment_sizes"].split(";") if s and int(float(s)) >= 4)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path, help="folder with records/ and tables/ (the shipped study)")
    ap.add_argument("new_records", type=Path, help="export of the rerun (collisions.csv ...)")
    ap.add_argument("new_tables", type=Path, help="tables of the rerun (b_averaged.csv)")
    args = ap.parse_args(argv)
    old, new = collisions(args.old / "records"), collisions(args.new_records)
    missing = sorted(set(new) - set(old))
    if missing:
        raise SystemExit(f"recipe_rerun_compare: {len(missing)} rerun ids not in the old "
                         f"records (e.g. {missing[0]}): not the same state points")
    same_stop = same_steps = same_outcome = 0
    moved = []
    for rid, b in sorted(new.items()):
        a = old[rid]
        if a["stop"] == "geometric miss" and b["stop"] == "geometric miss":
            continue
        ea, eb = json.loads(a["extra"]), json.loads(b["extra"])
        outcome_a = (float(a["largest_fraction"]), n_big(a), a["C_phi"])
        outcome_b = (float(b["largest_fraction"]), n_big(b), b["C_phi"])
        same_stop += a["stop"] == b["stop"]
        same_steps += ea.get("steps") == eb.get("steps")
        if outcome_a == outcome_b:
            same_outcome += 1
        else:
            moved.append((rid, a, b, ea, eb, outcome_a, outcome_b))
    hits = sum(1 for r in new.values() if r["stop"] != "geometric miss")
    print(f"{len(new)} state points, {hits} collisions (not geometric misses) compared by run id")
    print(f"  same stop reason {same_stop}/{hits}, same number of steps {same_steps}/{hits}, "
          f"same outcome (largest fraction, fragments >= 4, C_phi) {same_outcome}/{hits}")
    for rid, a, b, ea, eb, oa, ob in moved:
        print(f"  {rid[:8]} E {float(a['E_over_N_Ebr']):.3g} b {a['b_over_bmax']} o "
              f"{a['orientation_seed']}: {a['stop']} at {ea.get('steps')} steps -> {b['stop']} "
              f"at {eb.get('steps')}; largest {oa[0]:.4f} -> {ob[0]:.4f}, N(>=4) {oa[1]} -> "
              f"{ob[1]}, C_phi {oa[2] or '-'} -> {ob[2] or '-'}")
    rows_old = {(r["family"], r["energy"]): r
                for r in csv.DictReader(open(args.old / "tables" / "b_averaged.csv"))}
    print("\nb-averaged quantities, rerun against shipped (difference / combined jackknife error)")
    print("family energy " + " ".join(f"{q:>26}" for q in QUANTITIES))
    for r in csv.DictReader(open(args.new_tables / "b_averaged.csv")):
        o = rows_old.get((r["family"], r["energy"]))
        if o is None:
            continue
        cells = []
        for q in QUANTITIES:
            try:
                x, y = float(o[q]), float(r[q])
                ex, ey = float(o[q + "_err"] or 0), float(r[q + "_err"] or 0)
            except (ValueError, KeyError):
                cells.append(f"{'-':>26}")
                continue
            if math.isnan(x) or math.isnan(y):
                cells.append(f"{'-':>26}")
                continue
            err = math.hypot(ex, ey)
            z = f"{(y - x) / err:+.1f}s" if err > 0 else ("same" if x == y else "differs")
            cells.append(f"{x:8.3f} -> {y:8.3f} ({z:>6})")
        print(f"{r['family']:>6} {r['energy']:>6} " + " ".join(cells))


if __name__ == "__main__":
    main()
