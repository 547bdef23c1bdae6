#!/usr/bin/env python
"""Timestep against outcome in the energetic regime (issue 16): the campaign runner's recorded
outcomes of the same head-on collisions at several timesteps, as a campaign runs them.

Two BPCA aggregates (seeds 1 and 2, ``--n`` monomers each, 0.6 um silica) collide head-on at
E/(N E_br) = ``--energy`` (3.66: 4.0 m/s) in ``--orientations`` orientations, each with every
combination of

* ``ndt``: dt = T/ndt outside the impact (the runner's ``numerical.ndt``, default 50), and
* ``impact``: the cap dt <= impact x deltac/vmax during the impact (``numerical.
  impact_dt_fraction``, default 1; vmax adapted per chunk, ``adapt_dt``),

all other numerics at the campaign defaults (stop criterion, removal). Per setting it prints
and writes the mean over orientations (± standard error) of what a campaign records: the
largest fragment's mass fraction, the number of fragments of >= 4 monomers, the mass-weighted
phi_sigma of the fragments of >= 4 monomers, the dissipated fraction of the impact energy
(total and per channel), the budget closure, steps and wall time, and the paired differences
(same orientation) against the finest setting (smallest ndt x impact step), with their
standard errors. The runs are a campaign folder (``--root``): a killed study resumes.

    .venv/bin/python benchmarks/accuracy_energetic.py --root R --n 200 --orientations 1 2 3 4 \\
        --ndt 25 50 100 --impact 1 0.5
    .venv/bin/python benchmarks/accuracy_energetic.py --root R --n 1000 --orientations 1 2 \\
        --ndt 25 50 --impact 1 0.5
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflows"))

from dustagg.campaign import Campaign, expand_grid  # noqa: E402
from dustagg.campaign.lammps_runner import LammpsRunner  # noqa: E402

CHANNELS = ("breaking", "asperity", "damping", "rolling", "sliding", "twisting")


def outcome(rec: dict) -> dict:
    """The recorded quantities of one collision record (``Campaign.results()`` dict)."""
    sizes = np.asarray(rec["fragment_sizes"], dtype=float)
    n = sizes.sum()
    big = [f for f in rec["fragments"] if f["n"] >= 4 and f.get("phi_sigma") is not None]
    w = np.array([f["n"] for f in big], dtype=float)
    phi = float(np.sum(w * [f["phi_sigma"] for f in big]) / w.sum()) if len(big) else math.nan
    ex = rec["extra"]
    e = float(rec["E"])
    d = {c: float(rec["dissipated"].get(c, 0.0)) / e for c in CHANNELS}
    return {"largest": float(sizes.max() / n), "n_ge4": float((sizes >= 4).sum()),
            "phi_sigma_ge4": phi, "dissipated": sum(d.values()),
            **{f"d_{c}": v for c, v in d.items()},
            "closure": float(ex["energy_budget"]["closure"]), "steps": float(ex["steps"]),
            "wall_s": float(ex["wall_s"]), "settled": ex["stop"] == "settled",
            "dt_min": float(ex["dt_range_s"][0]), "dt_max": float(ex["dt_range_s"][1])}


def mean_se(x) -> tuple[float, float]:
    x = np.asarray([v for v in x if not math.isnan(v)], dtype=float)
    if len(x) == 0:
        return math.nan, math.nan
    return float(x.mean()), float(x.std(ddof=1) / math.sqrt(len(x))) if len(x) > 1 else math.nan


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", required=True, type=Path, help="campaign folder (resumable)")
    ap.add_argument("--n", type=int, default=200, help="monomers per aggregate")
    ap.add_argument("--energy", type=float, default=3.66, help="E/(N E_br)")
    ap.add_argument("--orientations", type=int, nargs="+", default=[1, 2, 3, 4])
    ap.add_argument("--ndt", type=int, nargs="+", default=[25, 50, 100])
    ap.add_argument("--impact", type=float, nargs="+", default=[1.0, 0.5],
                    help="numerical.impact_dt_fraction values")
    ap.add_argument("--out", type=Path, help="CSV of the table (default ROOT/accuracy.csv)")
    args = ap.parse_args(argv)
    spec = {"base": {"aggregates": [{"builder": "bpca", "params": {"n": args.n, "seed": 1}},
                                    {"builder": "bpca", "params": {"n": args.n, "seed": 2}}],
                     "material": "silica", "orientation_seed": 1, "b_over_bmax": 0.0,
                     "E_over_N_Ebr": args.energy, "numerical": {"ndt": 50}},
            "grid": {"numerical.ndt": args.ndt, "numerical.impact_dt_fraction": args.impact,
                     "orientation_seed": args.orientations}}
    sps = expand_grid(spec)
    camp = Campaign(args.root)
    t0 = time.perf_counter()
    summary = camp.run(sps, LammpsRunner(), stop_on_error=True)
    print(f"accuracy_energetic: {len(sps)} collisions ({len(summary.ran)} run now) in "
          f"{time.perf_counter() - t0:.0f} s", flush=True)
    results = {r["run_id"]: r for r in camp.results()}
    rows: dict[tuple, dict[int, dict]] = {}
    for sp in sps:
        key = (sp["numerical"]["ndt"], sp["numerical"]["impact_dt_fraction"])
        rows.setdefault(key, {})[sp["orientation_seed"]] = outcome(
            results[camp.init_run(sp).id])
    # finest: the smallest late-phase and impact steps
    ref_key = (max(args.ndt), min(args.impact))
    ref = rows[ref_key]
    qty = ["largest", "n_ge4", "phi_sigma_ge4", "dissipated", *[f"d_{c}" for c in CHANNELS],
           "closure", "steps", "wall_s"]
    table = []
    for key in sorted(rows, key=lambda k: (k[0], -k[1])):
        per = rows[key]
        row = {"ndt": key[0], "impact_dt_fraction": key[1], "n": len(per),
               "settled": sum(o["settled"] for o in per.values()),
               "dt_min": min(o["dt_min"] for o in per.values()),
               "dt_max": max(o["dt_max"] for o in per.values())}
        for q in qty:
            row[q], row[f"{q}_se"] = mean_se([o[q] for o in per.values()])
            if q not in ("steps", "wall_s", "closure"):
                diffs = [per[k][q] - ref[k][q] for k in per if k in ref]
                row[f"{q}_diff"], row[f"{q}_diff_se"] = mean_se(diffs)
        table.append(row)
    out = args.out or args.root / "accuracy.csv"
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    print(f"\n{2 * args.n} monomers head-on at E/(N E_br) = {args.energy}, orientations "
          f"{args.orientations}; mean ± s.e.; [paired difference against ndt {ref_key[0]}, "
          f"impact {ref_key[1]}]")
    hdr = ("ndt", "impact", "settled", "dt range [s]", "largest", "N(>=4)", "phi_sigma(>=4)",
           "dissipated/E", "closure", "steps", "wall [s]")
    print(" | ".join(hdr))
    for r in table:
        def cell(q, digits=3):
            s = f"{r[q]:.{digits}f} ± {r[q + '_se']:.{digits}f}"
            if f"{q}_diff" in r and (r["ndt"], r["impact_dt_fraction"]) != ref_key:
                s += f" [{r[q + '_diff']:+.{digits}f} ± {r[q + '_diff_se']:.{digits}f}]"
            return s
        print(" | ".join([str(r["ndt"]), f"{r['impact_dt_fraction']:g}",
                          f"{r['settled']}/{r['n']}", f"{r['dt_min']:.3g}-{r['dt_max']:.3g}",
                          cell("largest"), cell("n_ge4", 1), cell("phi_sigma_ge4"),
                          cell("dissipated"), f"{r['closure']:.2e} ± {r['closure_se']:.1e}",
                          f"{r['steps']:.0f}", f"{r['wall_s']:.0f}"]))
    print("\nper channel (dissipated / E, mean; [paired difference]):")
    for r in table:
        print(f"  ndt {r['ndt']} impact {r['impact_dt_fraction']:g}: " + ", ".join(
            f"{c} {r['d_' + c]:.4f}" + (f" [{r['d_' + c + '_diff']:+.4f}]"
                                        if "d_" + c + "_diff" in r else "") for c in CHANNELS))
    print(f"\nwrote {out}")
    (args.root / "accuracy.json").write_text(json.dumps(table, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
