#!/usr/bin/env python
"""Build time and peak memory of every aggregate builder against N, and the time of the
orientation-averaged projected area; prints a table (medians over repeats).

Usage
-----
PYTHONPATH=workflows .venv/bin/python benchmarks/bench_aggregates.py            # full table
PYTHONPATH=workflows .venv/bin/python benchmarks/bench_aggregates.py --quick    # small sizes
PYTHONPATH=workflows .venv/bin/python benchmarks/bench_aggregates.py --study conventions

``--study`` runs one of the structure studies of docs/structure-conventions.md instead of the
timing table (``conventions``: phi_sigma of tunable PCA under each law convention at the
publication's kf = 1.6, N = 1000; ``growth``: Df of thermal BCCA with and without rotation;
``hierarchical``: core and projectile filling factors; ``family``: the target-phi_sigma
families).  ``--seeds`` and ``--n`` set the ensemble.

Timing runs are untraced; the peak memory column is from one extra run under tracemalloc
(Python and NumPy heap allocations of the build, not the interpreter's baseline RSS).
Published reference (tunable CCA, Moteki 2019 C++ code): 72 s at N = 16384, 3784 s at
N = 65536.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflows"))

from dustagg.aggregates import (ProjectedArea, build_bcca, build_bcca_thermal,  # noqa: E402
                                build_bpca, build_chain, build_close_packed, build_hierarchical,
                                build_rbd_cake, build_tunable_cca, build_tunable_pca)

R0 = 0.6e-6

CASES = {
    # name: (callable(n, seed), full sizes, quick sizes)
    "bpca": (lambda n, s: build_bpca(n, R0, s, progress=False), [1000, 10000, 100000], [1000, 10000]),
    "bcca (copies)": (lambda n, s: build_bcca(n, R0, s), [1024, 8192, 65536], [1024, 8192]),
    "bcca (independent)": (lambda n, s: build_bcca(n, R0, s, copies=False), [1024, 8192, 65536],
                           [1024]),
    "bcca-thermal ballistic": (lambda n, s: build_bcca_thermal(n, R0, s), [256, 1024], [256]),
    "bcca-thermal gas tau=3ms": (lambda n, s: build_bcca_thermal(n, R0, s, stopping_time=3e-3),
                                 [64, 256], [64]),
    "tunable-pca Df=1.8 kf=1.3": (lambda n, s: build_tunable_pca(n, 1.8, 1.3, R0, s),
                                  [1000, 10000], [1000]),
    "tunable-cca Df=1.8 kf=1.3": (lambda n, s: build_tunable_cca(n, 1.8, 1.3, R0, s),
                                  [1000, 16384, 65536], [1000]),
    "tunable-cca Df=1.5 kf=1.6": (lambda n, s: build_tunable_cca(n, 1.5, 1.6, R0, s),
                                  [1000, 16384], [1000]),
    "rbd cake": (lambda n, s: build_rbd_cake(n, R0, s), [1000, 10000, 100000], [1000]),
    "hierarchical (16-monomer BPCA projectiles)": (
        lambda n, s: build_hierarchical(n, 16, R0, s), [1024, 16384], [1024]),
    "chain": (lambda n, s: build_chain(n, R0), [100000], [10000]),
    "fcc": (lambda n, s: build_close_packed(n, R0, lattice="fcc"), [100000], [10000]),
}


def timed(fn, *args):
    t = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t, out


def peak_mb(fn, *args):
    tracemalloc.start()
    try:
        fn(*args)
        return tracemalloc.get_traced_memory()[1] / 2 ** 20
    finally:
        tracemalloc.stop()


def _phi(agg, seed=0):
    return ProjectedArea(rtol=0.005, seed=seed).compute(agg).phi_sigma


def study_conventions(seeds, n=1000):
    """phi_sigma of tunable PCA (kf = 1.6; Df = 1.5, 2.0, 2.5) under each law convention,
    and of BPCA, at N = n, mean and standard deviation over seeds."""
    from dustagg.aggregates.builders.tunable import KF_LENGTHS, LAW_RADII
    from dustagg.aggregates.core import InfeasibleError
    published = {1.5: 0.07, 2.0: 0.09, 2.5: 0.16}
    print(f"# phi_sigma at N={n}, kf=1.6, seeds {list(seeds)} (mean +- std); published: "
          "0.07 / 0.09 / 0.16, BPCA 0.13")
    print(f"{'law_radius':12s} {'kf_length':9s} " + " ".join(f"{'Df=' + str(d):>15s}"
                                                           for d in published) + "  s/build")
    combos = [(r, "radius") for r in LAW_RADII] + [("rg_point", "diameter")]
    for lr, kl in combos:
        cells, t0, nb = [], time.perf_counter(), 0
        for df in published:
            vals = []
            for s in seeds:
                for start in ("law", "approach"):
                    try:
                        agg = build_tunable_pca(n, df, 1.6, R0, s, law_radius=lr,
                                                kf_length=kl, start=start, max_restarts=3)
                        break
                    except InfeasibleError:
                        agg = None
                if agg is not None:
                    vals.append(_phi(agg)); nb += 1
            cells.append(f"{np.mean(vals):7.4f}+-{np.std(vals, ddof=1):.4f}" if len(vals) > 1
                         else f"{'infeasible':>15s}")
        print(f"{lr:12s} {kl:9s} " + " ".join(f"{c:>15s}" for c in cells)
              + f"  {(time.perf_counter() - t0) / max(nb, 1):.2f}", flush=True)
    vals = [_phi(build_bpca(n, R0, s, progress=False)) for s in seeds]
    print(f"{'BPCA':22s} {np.mean(vals):7.4f}+-{np.std(vals, ddof=1):.4f}", flush=True)


def study_growth(seeds, n=1024, pool=8, tau=1e-2, cases="ballistic,gas"):
    """Df of thermal BCCA with and without rotation, ballistic and in a gas (stopping time
    tau), database pairing (pool clusters per generation, so each generation's Rg is an
    ensemble mean over pool x seeds), fitted from dimers (N >= 2) and from N >= 16."""
    from dustagg.aggregates import build_bcca_thermal, fit_fractal_growth
    print(f"# thermal BCCA, N up to {n}, pairing=database pool={pool}, seeds {list(seeds)}; "
          f"gas: stopping_time={tau} s; Df from the growth sequence (mean Rg per generation)")
    print(f"{'case':28s} {'Df N>=2':>14s} {'kf':>6s} {'Df N>=16':>14s} {'kf':>6s} "
          f"{'s/build':>8s}")
    for gas in [g for g in (False, True) if ("gas" if g else "ballistic") in cases]:
        for rot in (True, False):
            t0 = time.perf_counter()
            rg = []
            for s in seeds:
                a = build_bcca_thermal(n, R0, s, rotation=rot, pairing="database", pool=pool,
                                       stopping_time=tau if gas else None, progress=False)
                rg.append(a.history["rg"])
            ns = a.history["n"]
            rg = np.mean(rg, axis=0)
            f2 = fit_fractal_growth(ns, rg, R0, n_min=2)
            f16 = fit_fractal_growth(ns, rg, R0, n_min=16)
            name = ("gas" if gas else "ballistic") + (", rotating" if rot else ", no rotation")
            print(f"{name:28s} {f2['df']:7.3f}+-{f2['df_err']:.3f} {f2['kf']:6.3f} "
                  f"{f16['df']:7.3f}+-{f16['df_err']:.3f} {f16['kf']:6.3f} "
                  f"{(time.perf_counter() - t0) / len(seeds):8.1f}", flush=True)
            print("    N  " + " ".join(f"{int(x):6d}" for x in ns))
            print("  Rg/r0" + " ".join(f"{x / R0:6.2f}" for x in rg), flush=True)


def study_family(seeds, n=200, targets=(0.122, 0.155, 0.189, 0.251)):
    """Tunable-PCA families at the issue's four phi_sigma,ini (N = n): Df chosen at kf = 1.6,
    and, where that range does not reach, kf chosen at Df = 1.5 (low phi) or Df = 2.8."""
    from dustagg.aggregates import build_phi_family
    from dustagg.aggregates.core import InfeasibleError
    print(f"# phi_sigma families, tunable PCA, N={n}, seeds {list(seeds)}, rtol 2 %")
    print(f"{'target':>7s} {'vary':>5s} {'value':>7s} {'fixed':>10s} {'mean':>7s} {'std':>7s} "
          f"{'sem':>7s} {'builds':>6s} {'s':>6s}")
    for t in targets:
        t0 = time.perf_counter()
        fam = None
        for kw in (dict(vary="df", kf=1.6), dict(vary="kf", df=1.5), dict(vary="kf", df=2.8)):
            try:
                fam = build_phi_family(n, t, seeds=seeds, **kw)
                break
            except InfeasibleError as e:
                print(f"  {t}: {kw}: {e}", flush=True)
        if fam is None:
            continue
        fixed = {k: v for k, v in fam.params.items() if k in ("df", "kf") and k != fam.vary}
        print(f"{t:7.3f} {fam.vary:>5s} {fam.params[fam.vary]:7.4f} {str(fixed):>10s} "
              f"{fam.mean:7.4f} {fam.std:7.4f} {fam.sem:7.4f} {len(fam.trials):6d} "
              f"{time.perf_counter() - t0:6.1f}", flush=True)


def study_hierarchical(seeds, n=2048, sizes=(16, 64),
                       kinds=("bpca", "bcca", "bcca-independent", "bcca-thermal")):
    """Core filling factor (inside R_out/2) of hierarchical targets against the filling
    factor of their projectiles (phi_sigma, mean over len(seeds) projectiles built alone)."""
    from dustagg.aggregates import (build_bcca, build_bcca_thermal, core_filling_factor,
                                    core_profile)
    proj = {"bpca": lambda m, s: build_bpca(m, R0, s, progress=False),
            "bcca": lambda m, s: build_bcca(m, R0, s),
            "bcca-independent": lambda m, s: build_bcca(m, R0, s, copies=False),
            "bcca-thermal": lambda m, s: build_bcca_thermal(m, R0, s, pairing="independent")}
    print(f"# hierarchical targets N={n}, seeds {list(seeds)}: phi_core = phi(< R_out/2); "
          "phi_p = projectile phi_sigma; profile phi(< f R_out) for f = 0.2 0.3 0.5 0.7 1")
    print(f"{'projectile':18s} {'N_p':>4s} {'phi_p':>7s} {'phi_core':>14s} {'ratio':>6s} "
          f"{'phi_sigma':>9s}  profile")
    for kind in kinds:
        for m in sizes:
            t0 = time.perf_counter()
            php = np.mean([_phi(proj[kind](m, 100 + s)) for s in seeds])
            cores, phis, profs = [], [], []
            for s in seeds:
                a = build_hierarchical(n, m, R0, s, projectile=kind)
                cores.append(core_filling_factor(a)); phis.append(_phi(a))
                profs.append(core_profile(a, [0.2, 0.3, 0.5, 0.7, 1.0])[1])
            pr = " ".join(f"{x:.3f}" for x in np.mean(profs, axis=0))
            print(f"{kind:18s} {m:4d} {php:7.4f} {np.mean(cores):7.4f}+-{np.std(cores):.4f} "
                  f"{np.mean(cores) / php:6.3f} {np.mean(phis):9.4f}  {pr}  "
                  f"({time.perf_counter() - t0:.0f} s)", flush=True)


def study_kf_equivalent(seeds, n=1000):
    """The kf (point-mass law) at which tunable PCA of Df = 1.5, 2.0, 2.5 reaches the
    published phi_sigma = 0.07, 0.09, 0.16 at N = n; compared with 1.6 and with what a
    diameter-based kf = 1.6 means in radius units, 1.6 * 2^-Df."""
    from dustagg.aggregates import build_phi_family
    from dustagg.aggregates.core import InfeasibleError
    print(f"# kf reproducing the published phi_sigma, tunable PCA N={n}, seeds {list(seeds)}")
    print(f"{'Df':>4s} {'target':>7s} {'kf':>7s} {'mean':>7s} {'std':>7s} {'1.6*2^-Df':>9s}")
    for df, t in ((1.5, 0.07), (2.0, 0.09), (2.5, 0.16)):
        try:
            fam = build_phi_family(n, t, vary="kf", df=df, seeds=seeds, bounds=(0.15, 1.6),
                                   rtol=0.03)
        except InfeasibleError as e:
            print(f"{df:4.1f} {t:7.3f}  {e}", flush=True)
            continue
        print(f"{df:4.1f} {t:7.3f} {fam.params['kf']:7.4f} {fam.mean:7.4f} {fam.std:7.4f} "
              f"{1.6 * 2 ** -df:9.3f}", flush=True)


STUDIES = {"conventions": study_conventions, "growth": study_growth, "family": study_family,
           "kf_equivalent": study_kf_equivalent,
           "hierarchical": study_hierarchical}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    ap.add_argument("--repeats", type=int, default=3,
                    help="timing repeats for N <= 20000 (larger N: 1)")
    ap.add_argument("--only", default=None, help="substring of the builder names to run")
    ap.add_argument("--no-memory", action="store_true", help="skip the tracemalloc run")
    ap.add_argument("--study", choices=sorted(STUDIES), default=None,
                    help="run a structure study (docs/structure-conventions.md) instead")
    ap.add_argument("--seeds", type=int, default=4, help="ensemble size of a study")
    ap.add_argument("--n", type=int, default=None, help="aggregate size of a study")
    ap.add_argument("--pool", type=int, default=None, help="growth study: database size")
    ap.add_argument("--tau", type=float, default=None, help="growth study: stopping time (s)")
    ap.add_argument("--cases", default=None,
                    help="growth study: 'ballistic' or 'gas' only")
    a = ap.parse_args(argv)
    if a.study:
        kw = {k: v for k, v in dict(n=a.n, pool=a.pool, tau=a.tau, cases=a.cases).items()
              if v is not None}
        STUDIES[a.study](range(a.seeds), **kw)
        return
    print(f"# dustagg aggregate benchmark  python {platform.python_version()}  "
          f"{platform.processor() or platform.machine()}  cpus={os.cpu_count()}  (1 core used)")
    print(f"{'builder':44s} {'N':>7s} {'median s':>9s} {'reps':>4s} {'peak MiB':>9s}")
    for name, (fn, full, quick) in CASES.items():
        if a.only and a.only not in name:
            continue
        for n in (quick if a.quick else full):
            reps = a.repeats if n <= 20000 else 1
            ts = [timed(fn, n, s)[0] for s in range(reps)]
            mem = float("nan") if a.no_memory else peak_mb(fn, n, 0)
            print(f"{name:44s} {n:7d} {statistics.median(ts):9.3f} {reps:4d} {mem:9.2f}",
                  flush=True)
    if a.only and "area" not in a.only:
        return
    print()
    print(f"{'projected area of a BPCA (rtol 0.005)':44s} {'N':>7s} {'median s':>9s} "
          f"{'reps':>4s} {'orients':>9s}")
    for n in ([1000, 10000] if a.quick else [1000, 10000, 100000]):
        agg = build_bpca(n, R0, 1, progress=False)
        res = [timed(lambda: ProjectedArea(rtol=0.005, seed=s).compute(agg)) for s in range(3)]
        print(f"{'':44s} {n:7d} {statistics.median(t for t, _ in res):9.3f} {3:4d} "
              f"{res[0][1].n_orientations:9d}", flush=True)


if __name__ == "__main__":
    main()
