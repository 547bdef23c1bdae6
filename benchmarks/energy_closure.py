#!/usr/bin/env python
"""The energy budget of one collision chunk by chunk, channel by channel (issue 16: where the
closure comes from). Two BPCA aggregates (seeds 1, 2, ``--n`` monomers each, 0.6 um silica)
head-on at E/(N E_br) = ``--energy`` in orientation ``--orientation``, run by the campaign
runner with ``--numerical`` (JSON, e.g. '{"friction": "off"}' or '{"impact_dt_fraction":
0.25}'; removal is off unless given, so the closure has no left-the-scene term). After every
chunk it reads the deck's energy file and prints

    closure = (ke + rot + pe + dissipated - E_tot,0) / E      and each dissipated channel / E

    .venv/bin/python benchmarks/energy_closure.py --root R [--n 200] [--energy 3.66] \\
        [--orientation 1] [--numerical '{"impact_dt_fraction": 0.25}'] [--every 12]

This is how the friction booking error of docs/friction.md was found: 1.40e-2 at the default
step, 3.72e-3 with impact_dt_fraction 0.25 (first order in the impact step), 2.2e-4 with
friction off; 5.3e-5 after the fix (2 x 200, orientation 1).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflows"))

from dustagg.campaign import Campaign, expand_grid  # noqa: E402
from dustagg.campaign.lammps_runner import LammpsRunner, LocalEngine, read_energies  # noqa: E402

CHANNELS = ("breaking", "asperity", "damping", "rolling", "sliding", "twisting")


class RecordingEngine(LocalEngine):
    """The in-process engine, keeping the energy line of every chunk it runs."""

    def __init__(self):
        super().__init__()
        self.rows = []

    def run_chunk(self, variables, log):
        super().run_chunk(variables, log)
        path = Path(variables["energies"])
        if variables.get("nsteps", 0) and path.is_file():
            step, e = read_energies(path)
            self.rows.append((step, e))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", required=True, type=Path, help="campaign folder")
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--energy", type=float, default=3.66)
    ap.add_argument("--orientation", type=int, default=1)
    ap.add_argument("--numerical", type=json.loads, default={})
    ap.add_argument("--every", type=int, default=12, help="print about this many chunk lines")
    args = ap.parse_args(argv)
    spec = {"base": {"aggregates": [{"builder": "bpca", "params": {"n": args.n, "seed": 1}},
                                    {"builder": "bpca", "params": {"n": args.n, "seed": 2}}],
                     "material": "silica", "orientation_seed": args.orientation,
                     "b_over_bmax": 0.0, "E_over_N_Ebr": args.energy,
                     "numerical": {"remove": "off", **args.numerical}}, "grid": {}}
    (sp,) = expand_grid(spec)
    camp = Campaign(args.root)
    engine = RecordingEngine()
    camp.run([sp], LammpsRunner(engine=engine), stop_on_error=True)
    run_dir = args.root / camp.init_run(sp).id
    ts = json.loads((run_dir / "timescales.json").read_text())
    rec = {r["run_id"]: r for r in camp.results()}[run_dir.name]
    ex = rec["extra"]
    print(f"{2 * args.n} monomers at E/(N E_br) {args.energy}, orientation {args.orientation}, "
          f"numerical {args.numerical}: {ex['stop']} after {ex['steps']} steps, dt "
          f"{ex['dt_range_s'][0]:.3g}-{ex['dt_range_s'][1]:.3g} s; closure "
          f"{ex['energy_budget']['closure']:.3e}")
    if not engine.rows:
        print("(no chunk run in this process: the run was finished before; use a new --root)")
        return 0
    print("      step   closure    ke/E   " + " ".join(f"{c:>9}" for c in CHANNELS))
    stride = max(1, len(engine.rows) // args.every)
    for i, (step, e) in enumerate(engine.rows):
        if i % stride and i != len(engine.rows) - 1:
            continue
        total = e[10] + e[11] + e[12] + e[4:10].sum()
        print(f"  {step:8d} {(total - ts['etot0']) / ts['ke0']:+.3e} {e[10] / ts['ke0']:7.3f}   "
              + " ".join(f"{x / ts['ke0']:9.3e}" for x in e[4:10]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
