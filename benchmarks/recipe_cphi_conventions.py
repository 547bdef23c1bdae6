#!/usr/bin/env python
"""C_phi of hit-and-stick collisions under two averaging conventions of phi_sigma (issue 17,
"where ours differs"): is the published low-energy compaction a convention of the average?

phi_sigma = N r0^3 / R_sigma^3 with R_sigma from the projected area A over random orientations.
The project averages the area first (R_sigma = sqrt(<A>/pi), `dustagg.aggregates.metrics`);
an average of phi_sigma itself over orientations, <N r0^3 / (A_k/pi)^(3/2)>, is larger by
Jensen's inequality, and more so for an elongated (merged) aggregate whose areas scatter more
than those of one aggregate. For every settled collision of a campaign folder at one energy
node whose outcome is one fragment (hit and stick), this takes the merged aggregate (the last
kept chunk's final dump) and aggregate 1 as it started (the first N1 atoms of collision.data),
measures their projected areas over the same random orientations, and prints

    C_phi(<A>)      = phi_sigma(<A>; merged) / phi_sigma(<A>; aggregate 1)   (the tables' C_phi)
    C_phi(<phi>)    = <phi_sigma(A_k); merged> / <phi_sigma(A_k); aggregate 1>

per collision and their means over the collisions of each b.

    .venv/bin/python benchmarks/recipe_cphi_conventions.py RUNS_ROOT [RUNS_ROOT ...] \\
        [--energy 5.72e-4] [--max 36]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflows"))

from dustagg.aggregates.io import read_lammps_data  # noqa: E402
from dustagg.aggregates.metrics import ProjectedArea  # noqa: E402
from dustagg.campaign.lammps_runner import read_final_dump  # noqa: E402


def phi_conventions(x, r, seed):
    """(phi_sigma from the mean area, mean over orientations of phi_sigma) of spheres x, r."""
    pa = ProjectedArea(rtol=0.003, seed=seed, min_orientations=200).compute((x, r))
    return pa.phi_sigma, float(np.mean((r ** 3).sum() / (pa.areas / np.pi) ** 1.5))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("roots", nargs="+", type=Path)
    ap.add_argument("--energy", type=float, default=5.72e-4, help="the state points' extra.energy")
    ap.add_argument("--max", type=int, default=36, help="collisions per folder at most")
    args = ap.parse_args(argv)
    for root in args.roots:
        by_b = defaultdict(list)
        count = 0
        for run in sorted(p for p in root.iterdir() if (p / "result.json").is_file()):
            sp = json.loads((run / "statepoint.json").read_text())
            if abs(sp.get("extra", {}).get("energy", -1) / args.energy - 1) > 1e-3:
                continue
            rec = json.loads((run / "result.json").read_text())
            if rec.get("miss") or len(rec["fragment_sizes"]) != 1 or not rec["extra"].get("settled"):
                continue
            dumps = sorted((run / "chunks").glob("*.final.dump"))
            if not dumps:
                continue
            fin = read_final_dump(dumps[-1])
            data = read_lammps_data(run / "collision.data")
            n1 = rec["N1"]
            order = np.argsort(data.ids)
            x1, r1 = data.positions[order][:n1], data.radii[order][:n1]
            seed = int(sp.get("orientation_seed", 0))
            m_area, m_phi = phi_conventions(fin["x"], fin["radius"], seed)
            a_area, a_phi = phi_conventions(x1, r1, seed)
            c1, c2 = m_area / a_area, m_phi / a_phi
            by_b[sp["b_over_bmax"]].append((c1, c2))
            print(f"  {run.name[:12]} b/bmax {sp['b_over_bmax']:<5} o {seed}: C_phi(<A>) {c1:.3f}"
                  f"  C_phi(<phi>) {c2:.3f}  (tables: aggregate 1 phi {rec['phi_sigma_1']:.4f}, "
                  f"here {a_area:.4f})", flush=True)
            count += 1
            if count >= args.max:
                break
        print(f"{root}: E node {args.energy:g}, {count} hit-and-stick collisions")
        allc = [c for v in by_b.values() for c in v]
        for b in sorted(by_b):
            c = np.array(by_b[b])
            print(f"  b/bmax {b:<5} n {len(c)}: C_phi(<A>) {c[:, 0].mean():.3f}  "
                  f"C_phi(<phi>) {c[:, 1].mean():.3f}")
        if allc:
            c = np.array(allc)
            print(f"  all        n {len(c)}: C_phi(<A>) {c[:, 0].mean():.3f} ± "
                  f"{c[:, 0].std(ddof=1) / np.sqrt(len(c)):.3f}  C_phi(<phi>) "
                  f"{c[:, 1].mean():.3f} ± {c[:, 1].std(ddof=1) / np.sqrt(len(c)):.3f}")


if __name__ == "__main__":
    main()
