"""The Paszun & Dominik (2009) recipe parameter study as campaign specs (``docs/recipe-study.md``).

Two studies, each a plain campaign spec (``{base, grid, zip}``, ``docs/campaigns.md``) that
``dustagg campaign run`` / ``ensemble`` / ``slurm`` run and resume like any other:

* **global**: equal-mass aggregates of N = 200 + 200 monomers in four families of initial
  filling factor φσ,ini = 0.122, 0.155, 0.189, 0.251 (tunable PCA, kf = 1.6, Df chosen by
  :func:`~dustagg.aggregates.build_phi_family` over seeds 0-5), 9 energies E/(N E_br),
  6 impact parameters b/b_max and 6 orientations: 4 x 9 x 6 x 6 = 1296 collisions;
* **local**: 1000-monomer targets of φσ ≈ 0.07, 0.09, 0.13, 0.16 (same construction at
  N = 1000) hit by one monomer (mass ratio 1e-3) at E/(N_µ E_br) = 0.23 ... 58.6, the same
  6 b and 6 orientations: 4 x 6 x 6 x 6 = 864 collisions.

Orientation k of a global family collides the family's aggregates of seeds k and (k+1) mod 6
(so each of the six aggregates is aggregate 1 once and aggregate 2 once, and the mean φσ over
the collisions' aggregates is the family's mean) with ``orientation_seed = k``; the same k is
used at every energy and b (common random numbers: differences between energies are not
blurred by a change of aggregates). Orientation k of a local family uses the target of seed k.

Every state point carries ``extra = {"study", "family", "energy"}`` (the study, the family's
target φσ and the energy node on the study's axis: E/(N E_br) global, E/(N_µ E_br) local),
which the table code (:mod:`dustagg.analysis.recipe_study`) groups by. A slice (a subset of
families, energies, b, orientations) produces exactly the state points -- and so the run
folders -- of the full grid that it selects: slices run into one campaign folder add up to
the full study, and a killed slice resumes.

CLI: ``dustagg recipe-study spec``, ``dustagg recipe-study export``, ``dustagg recipe-study
tables`` (registered in :mod:`dustagg.cli`).
"""

from __future__ import annotations

from ..atomic import atomic_write_json
from .campaign import CampaignError, expand_grid

__all__ = ["geometric_miss_fractions", "GLOBAL_FAMILIES", "LOCAL_FAMILIES", "GLOBAL_ENERGIES", "GLOBAL_ENERGIES_EROLL",
           "LOCAL_ENERGIES", "B_GRID", "N_ORIENTATIONS", "study_spec", "register",
           "STUDIES"]

#: b/b_max of the publication (6 values)
B_GRID = (0.0, 0.25, 0.5, 0.75, 0.875, 0.95)
#: orientations per (family, energy, b) in the publication
N_ORIENTATIONS = 6
#: E/(N E_br) of the global recipe (convention a)
GLOBAL_ENERGIES = (5.72e-4, 2.06e-2, 5.72e-2, 0.129, 0.229, 0.915, 3.66, 8.24, 14.6)
#: the same velocities as E/(N E_roll), as the publication prints them (compaction axis)
GLOBAL_ENERGIES_EROLL = (8.44e-4, 3.04e-2, 8.44e-2, 0.190, 0.337, 1.35, 5.40, 12.1, 21.6)
#: E/(N_mu E_br) of the local recipe
LOCAL_ENERGIES = (0.23, 0.92, 3.66, 14.6, 33.0, 58.6)

#: global families: target phi_sigma,ini -> tunable PCA parameters found by
#: build_phi_family(200, target, kf=1.6, seeds=range(6)) (docs/structure-conventions.md:
#: Df to 4 decimals; achieved mean and std over the six seeds)
GLOBAL_FAMILIES = {
    0.122: {"n": 200, "df": 1.2661, "kf": 1.6, "mean": 0.1199, "std": 0.0013},
    0.155: {"n": 200, "df": 1.6366, "kf": 1.6, "mean": 0.1571, "std": 0.0063},
    0.189: {"n": 200, "df": 2.0051, "kf": 1.6, "mean": 0.1878, "std": 0.0052},
    0.251: {"n": 200, "df": 2.3364, "kf": 1.6, "mean": 0.2500, "std": 0.0066},
}
#: local targets: target phi_sigma -> tunable PCA at N = 1000, kf = 1.6, Df from
#: build_phi_family(1000, target, kf=1.6, seeds=range(6)) (docs/recipe-study.md: Df to 4
#: decimals; achieved mean and std over the six seeds)
LOCAL_FAMILIES = {
    0.07: {"n": 1000, "df": 1.3654, "kf": 1.6, "mean": 0.0689, "std": 0.0013},
    0.09: {"n": 1000, "df": 1.5619, "kf": 1.6, "mean": 0.0888, "std": 0.0012},
    0.13: {"n": 1000, "df": 2.0899, "kf": 1.6, "mean": 0.1289, "std": 0.0085},
    0.16: {"n": 1000, "df": 2.3113, "kf": 1.6, "mean": 0.1571, "std": 0.0029},
}
#: monomers of the local projectile (mass ratio N2/N1 = 1e-3)
LOCAL_PROJECTILE_N = 1

STUDIES = {
    "global": {"name": "pd09-global", "families": GLOBAL_FAMILIES, "energies": GLOBAL_ENERGIES,
               "axis": "E_over_N_Ebr"},
    "local": {"name": "pd09-local", "families": LOCAL_FAMILIES, "energies": LOCAL_ENERGIES,
              "axis": "E_over_Nmu_Ebr"},
}


def _tunable(fam: dict, seed: int) -> dict:
    return {"builder": "tunable-pca",
            "params": {"n": fam["n"], "df": fam["df"], "kf": fam["kf"], "seed": int(seed),
                       "start": "approach"}}


def _pick(name, allowed, chosen, what):
    """``chosen`` (None: all) as a sorted subset of ``allowed``, matched to 3 significant
    digits (so ``0.155`` and ``1.55e-1`` name the same node)."""
    if chosen is None:
        return list(allowed)
    key = {float(f"{a:.3g}"): a for a in allowed}
    out = []
    for c in chosen:
        k = float(f"{float(c):.3g}")
        if k not in key:
            raise CampaignError(f"study_spec({name}): {what} {c!r} is not a node of the study; "
                                f"allowed {list(allowed)}")
        out.append(key[k])
    return sorted(set(out), key=list(allowed).index)


def study_spec(study: str = "global", families=None, energies=None, b_over_bmax=None,
               orientations=None, numerical: dict | None = None) -> dict:
    """Campaign spec of the study or of a slice of it.

    Parameters
    ----------
    study : {"global", "local"}
    families : iterable of float, optional
        Target φσ of the families to include (default all four).
    energies : iterable of float, optional
        Energy nodes (E/(N E_br) global, E/(N_µ E_br) local; default all).
    b_over_bmax : iterable of float, optional
        Impact parameters (default the six of :data:`B_GRID`).
    orientations : iterable of int, optional
        Orientation indices in 0..5 (default all six).
    numerical : dict, optional
        ``numerical`` of every state point (default: the runner's defaults). A different
        value makes different state points (and run folders) than the shipped specs.

    Returns
    -------
    dict
        ``{name, description, base, grid, zip}``; :func:`~.campaign.expand_grid` expands it.
    """
    if study not in STUDIES:
        raise CampaignError(f"study_spec: study = {study!r} must be one of {sorted(STUDIES)}")
    st = STUDIES[study]
    fams = _pick(study, list(st["families"]), families, "family")
    ens = _pick(study, st["energies"], energies, "energy")
    bs = _pick(study, B_GRID, b_over_bmax, "b/b_max")
    orients = list(range(N_ORIENTATIONS)) if orientations is None else sorted(
        {int(o) for o in orientations})
    if any(not 0 <= o < N_ORIENTATIONS for o in orients) or not orients:
        raise CampaignError(f"study_spec({study}): orientations {orientations!r} must be "
                            f"integers in 0..{N_ORIENTATIONS - 1}")
    for f in fams:
        if st["families"][f]["df"] is None:
            raise CampaignError(f"study_spec({study}): family {f} has no generator parameters "
                                "yet (LOCAL_FAMILIES): run build_phi_family first "
                                "(docs/recipe-study.md)")
    z = {"orientation_seed": [], "aggregates": [], "extra.family": []}
    for f in fams:
        fam = st["families"][f]
        for k in orients:
            if study == "global":
                aggs = [_tunable(fam, k), _tunable(fam, (k + 1) % N_ORIENTATIONS)]
            else:
                aggs = [_tunable(fam, k),
                        {"builder": "chain", "params": {"n": LOCAL_PROJECTILE_N}}]
            z["orientation_seed"].append(k)
            z["aggregates"].append(aggs)
            z["extra.family"].append(f)
    if study == "global":
        e_nodes = {"E_over_N_Ebr": list(ens), "extra.energy": list(ens)}
    else:  # E/(N E_br) = E/(N_mu E_br) N_mu / N
        n1, n2 = st["families"][fams[0]]["n"], LOCAL_PROJECTILE_N
        f = (n1 * n2 / (n1 + n2)) / (n1 + n2)
        e_nodes = {"E_over_N_Ebr": [e * f for e in ens], "extra.energy": list(ens)}
    base = {"aggregates": z["aggregates"][0], "material": "silica", "E_br_convention": "a",
            "orientation_seed": 0, "b_over_bmax": bs[0], "E_over_N_Ebr": e_nodes["E_over_N_Ebr"][0],
            "numerical": dict(numerical or {}),
            "extra": {"study": st["name"], "family": fams[0], "energy": ens[0]}}
    # energies and b form the grid; (family, orientation) and (E/(N E_br), energy node) are
    # zipped pairs: zip lists of equal length, crossed with the grid
    n_e = len(ens)
    zip_rows = {k: [v for v in vals for _ in range(n_e)] for k, vals in z.items()}
    zip_rows["E_over_N_Ebr"] = e_nodes["E_over_N_Ebr"] * len(z["orientation_seed"])
    zip_rows["extra.energy"] = e_nodes["extra.energy"] * len(z["orientation_seed"])
    spec = {"name": st["name"] if (families, energies, b_over_bmax, orientations) == (None,) * 4
            else st["name"] + "-slice",
            "description": (f"Paszun & Dominik 2009 {study} recipe study (docs/recipe-study.md): "
                            f"families {fams}, {st['axis']} {list(ens)}, b/b_max {bs}, "
                            f"orientations {orients}"),
            "base": base, "grid": {"b_over_bmax": bs}, "zip": zip_rows}
    return spec


def geometric_miss_fractions(study: str = "global", families=None, b_over_bmax=None,
                             orientations=None) -> dict:
    """Fraction of the orientations that are geometric misses (straight paths never meet),
    per (family, b/b_max), from the placement alone (no LAMMPS; the energy does not matter):
    ``{family: {b: fraction}}``. It tests how much of the ring average the misses take before
    any collision is run."""
    from .placement import collision_setup

    spec = study_spec(study, families=families, energies=[STUDIES[study]["energies"][0]],
                      b_over_bmax=b_over_bmax, orientations=orientations)
    out: dict = {}
    for sp in expand_grid(spec):
        f, b = sp["extra"]["family"], sp["b_over_bmax"]
        out.setdefault(f, {}).setdefault(b, []).append(bool(collision_setup(sp).geometric_miss))
    return {f: {b: sum(v) / len(v) for b, v in sorted(d.items())} for f, d in out.items()}


def _floats(text):
    if text is None:
        return None
    return [float(x) for x in str(text).replace(",", " ").split()]


def _cmd_spec(args):
    spec = study_spec(args.study, families=_floats(args.families),
                      energies=_floats(args.energies), b_over_bmax=_floats(args.b),
                      orientations=None if args.orientations is None
                      else [int(x) for x in _floats(args.orientations)])
    n = len(expand_grid(spec))
    atomic_write_json(args.out, spec)
    print(f"wrote {args.out}: {n} state points ({spec['description']})")
    return 0


def _cmd_export(args):
    from ..analysis.recipe_study import export_study_tables

    files = export_study_tables(args.roots, args.out)
    for k, v in files.items():
        print(f"  {k:<12} {v}")
    return 0


def _cmd_tables(args):
    from ..analysis.recipe_study import write_study_report

    files = write_study_report(args.sources, args.out, include_capped=args.include_capped,
                               plots=not args.no_plots, small_fraction=args.small_fraction,
                               misses_as_fragments=args.misses_as_fragments)
    print("wrote:")
    for k, v in files.items():
        print(f"  {k:<22} {v}")
    return 0


def _cmd_recipe(args):
    from ..analysis.recipe_study import recipe_from_tables
    from ..coagulation.config import sha256_file

    local = {"auto": None, "require": True, "none": False}[args.local]
    path = recipe_from_tables(args.sources, args.out, local=local)
    print(f"wrote {path}\nsha256 {sha256_file(path)}")
    return 0


def register(subparsers):
    """Add ``recipe-study`` (spec, export, tables, recipe) to the dustagg CLI."""
    p = subparsers.add_parser(
        "recipe-study", help="the Paszun & Dominik 2009 recipe study: specs and tables",
        description="Specs of the Paszun & Dominik 2009 parameter study (global: 4 families x "
                    "9 energies x 6 b x 6 orientations; local: mass ratio 1e-3) and its tables "
                    "in the publication's format (docs/recipe-study.md)")
    sub = p.add_subparsers(dest="recipe_study_command", metavar="SUBCOMMAND", required=True)

    s = sub.add_parser("spec", help="write the campaign spec of the study or of a slice")
    s.add_argument("study", choices=sorted(STUDIES), help="global or local")
    s.add_argument("--out", required=True, help="spec JSON to write")
    s.add_argument("--families", help="target phi_sigma of the families, comma-separated "
                                      "(default all four)")
    s.add_argument("--energies", help="energy nodes, comma-separated: E/(N E_br) global, "
                                      "E/(N_mu E_br) local (default all)")
    s.add_argument("--b", help="b/b_max values, comma-separated (default all six)")
    s.add_argument("--orientations", help="orientation indices 0..5, comma-separated "
                                          "(default all six)")
    s.set_defaults(func=_cmd_spec, command_label="dustagg recipe-study spec")

    e = sub.add_parser("export", help="compact tables (collisions.csv, fragments.csv, "
                                      "study_index.csv) of finished runs, for committing")
    e.add_argument("roots", nargs="+", help="campaign folders of the study")
    e.add_argument("--out", required=True, help="output folder")
    e.set_defaults(func=_cmd_export, command_label="dustagg recipe-study export")

    t = sub.add_parser("tables", help="tables in the publication's format, side by side with "
                                      "the published values, and plots")
    t.add_argument("sources", nargs="+", help="campaign folders or exported table folders")
    t.add_argument("--out", required=True, help="output folder")
    t.add_argument("--include-capped", action="store_true",
                   help="take runs stopped at the step cap into the tables (default: left "
                        "out, counted)")
    t.add_argument("--no-plots", action="store_true", help="tables only, no figures")
    t.add_argument("--small-fraction", type=float,
                   help="small/large fragment split as a fraction of the total mass, to test "
                        "the tables' dependence on it (default 0.25, docs/outcomes.md; C_phi "
                        "keeps m > M/4)")
    t.add_argument("--misses-as-fragments", action="store_true",
                   help="count a miss as an outcome of two fragments (the untouched "
                        "aggregates) instead of leaving it out of the fragment statistics; a "
                        "test of the publication's averaging, not the project's definition")
    t.set_defaults(func=_cmd_tables, command_label="dustagg recipe-study tables")

    r = sub.add_parser("recipe", help="the study's recipe (global and local tables) from the "
                                      "tables.json of `tables` runs, with its sha256")
    r.add_argument("sources", nargs="+", help="folders (or files) with tables.json, e.g. the "
                                              "global and the local study's")
    r.add_argument("--out", required=True, help="recipe JSON to write")
    r.add_argument("--local", choices=("auto", "require", "none"), default="auto",
                   help="local tables: when the sources have local rows (auto, default), "
                        "required, or left out")
    r.set_defaults(func=_cmd_recipe, command_label="dustagg recipe-study recipe")
