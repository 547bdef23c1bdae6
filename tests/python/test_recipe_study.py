"""The recipe study's specs and its tables in the publication's format (docs/recipe-study.md).

The table code is checked against a hand-made set of records whose every expected number is
worked out by hand in the comments (ring weights of b/b_max = 0, 0.5: ring edges 0, 0.25, 1,
w = 0.0625, 0.9375)."""

import json
import math

import pytest

from dustagg.atomic import json_safe
from dustagg.analysis.record import CollisionRecord, write_record_tables
from dustagg.analysis.recipe_study import (STUDY_RING_WEIGHTS, published_values, study_tables,
                                           write_study_index, write_study_report)
from dustagg.campaign.campaign import CampaignError, expand_grid
from dustagg.campaign.recipe_study import study_spec
from dustagg.campaign.statepoint import statepoint_id
from dustagg.cli import main

M0 = 1e-15
FAM = 0.155


def _rec(rid, sizes, b, seed, energy, phi1, frag_phi=(), miss=False, n2=None, phi2=None):
    """A record of N1 = N2 = sum(sizes)/2 (or N2 = n2, N1 the rest); frag_phi: phi_sigma of
    the first fragments; E = energy N E_br."""
    n = sum(sizes)
    n1, n2 = (n // 2, n // 2) if n2 is None else (n - n2, n2)
    frags = [{"index": i, "n": sizes[i], "mass": sizes[i] * M0, "phi_sigma": p,
              "R_out": 1e-6, "Rg": 1e-6, "coordination": 2.0} for i, p in enumerate(frag_phi)]
    return CollisionRecord(
        run_id=rid, material="silica", E_br_convention="a", E_roll=1e-16, E_br=1e-16,
        N1=n1, N2=n2, phi_sigma_1=phi1, phi_sigma_2=phi1 if phi2 is None else phi2, b_over_bmax=b, dv=1.0,
        E=energy * n * 1e-16, orientation_seed=seed, miss=miss,
        fragment_masses=[s * M0 for s in sizes], fragment_sizes=list(sizes), fragments=frags,
        dissipated={}, extra={"stop": "miss" if miss else "settled", "settled": True})


def _study():
    recs = [
        # energy 0.229, b = 0: sticking (o0) and erosion of two monomers (o1)
        _rec("a00", [20], 0.0, 0, 0.229, 0.10, [0.20]),           # C_phi = 0.20/0.10 = 2.0
        _rec("a01", [18, 1, 1], 0.0, 1, 0.229, 0.12, [0.18]),     # C_phi = 0.18/0.12 = 1.5
        # energy 0.229, b = 0.5: bouncing (o0), a miss (o1)
        _rec("a50", [10, 10], 0.5, 0, 0.229, 0.10, [0.10, 0.14]),  # C_phi = 0.12/0.10 = 1.2
        _rec("a51", [10, 10], 0.5, 1, 0.229, 0.12, miss=True),
        # energy 14.6, b = 0 (N = 12, small: k <= 3): small fragments six 1s, three 2s and
        # two 3s, counts proportional to k^-1, so the discrete MLE is exactly
        # P(k) ∝ k^(q-2) with q - 2 = -1: q = 1
        _rec("b00", [6, 3, 2, 1], 0.0, 0, 14.6, 0.10, [0.30]),    # C_phi = 3.0
        _rec("b01", [3, 2, 2, 1, 1, 1, 1, 1], 0.0, 1, 14.6, 0.12),
    ]
    index = {r.run_id: {"run_id": r.run_id, "study": "pd09-global", "family": FAM,
                        "energy": 0.229 if r.run_id.startswith("a") else 14.6,
                        "b_over_bmax": r.b_over_bmax, "orientation_seed": r.orientation_seed}
             for r in recs}
    return recs, index


def _row(rows, energy, b=None):
    out = [r for r in rows if r["energy"] == energy and (b is None or r["b_over_bmax"] == b)]
    assert len(out) == 1
    return out[0]


def test_per_b_table_by_hand():
    recs, index = _study()
    t = study_tables(recs, index)
    r = _row(t["per_b"], 0.229, 0.0)
    assert r["n_collisions"] == 2 and r["n_orientations"] == 2 and r["f_miss"] == 0
    assert r["M_G"] == pytest.approx(0.95, abs=1e-12)            # mean(20/20, 18/20)
    assert r["sigma_G"] == pytest.approx(0.05, abs=1e-12)        # population std of 1, 0.9
    assert r["M_G_err"] == pytest.approx(0.05, abs=1e-12)        # jackknife: s/sqrt(2)
    assert r["C_phi"] == pytest.approx(1.75, abs=1e-12)          # mean(2.0, 1.5)
    assert r["C_phi_err"] == pytest.approx(0.25, abs=1e-12)
    assert r["f_pwl"] == pytest.approx(2 / 40, abs=1e-12)
    assert r["M_r"] == pytest.approx(2 / 38, abs=1e-12)
    assert r["q"] == 0 and r["q_fit_status"] == "too few"       # 2 small fragments
    r = _row(t["per_b"], 0.229, 0.5)
    assert r["f_miss"] == 0.5 and r["n_hits"] == 1
    assert r["M_G"] == pytest.approx(0.5, abs=1e-12)
    assert r["C_phi"] == pytest.approx(1.2, abs=1e-12)
    assert math.isnan(r["M_G_err"])       # leaving o0 out leaves only the miss: M_G undefined
    # the phi_sigma_ini of the family: mean phi_sigma_1 of its collisions (0.10, 0.12 x 3 each)
    assert r["phi_sigma_ini"] == pytest.approx(0.11, abs=1e-12)


def test_b_averaged_table_by_hand():
    recs, index = _study()
    t = study_tables(recs, index)
    r = _row(t["b_averaged"], 0.229)
    assert r["b_grid"] == [0.0, 0.5]
    assert r["b_weights"] == pytest.approx([0.0625, 0.9375], abs=1e-15)
    # f_miss with the ring weights: 0.9375 * 0.5
    assert r["f_miss"] == pytest.approx(0.46875, abs=1e-12)
    # hit quantities with w (1 - f_miss) = 0.0625, 0.46875 renormalised:
    # M_G = (0.0625 * 0.95 + 0.46875 * 0.5) / 0.53125 = 47/85
    assert r["M_G"] == pytest.approx(47 / 85, abs=1e-12)
    # C_phi = (0.0625 * 1.75 + 0.46875 * 1.2) / 0.53125 = 43/34
    assert r["C_phi"] == pytest.approx(43 / 34, abs=1e-12)
    # jackknife: without o0: b = 0 gives 0.9 and b = 0.5 only a miss (weight 0): 0.9;
    # without o1: (0.0625 * 1.0 + 0.9375 * 0.5) / 1 = 0.53125; mean 0.715625,
    # err = sqrt(1/2 * 2 * 0.184375^2) = 0.184375
    assert r["M_G_err"] == pytest.approx(0.184375, abs=1e-12)
    # C_phi: without o0: 1.5; without o1: 0.0625 * 2 + 0.9375 * 1.2 = 1.25; err = 0.125
    assert r["C_phi_err"] == pytest.approx(0.125, abs=1e-12)
    assert r["n_collisions"] == 4 and r["n_orientations"] == 2
    # large fragments pooled over b: weights w (1 - f_miss) N_f = 0.0625 * 1 * 1 and
    # 0.9375 * 0.5 * 2 (the bounce leaves two): mean (0.0625 * 0.95 + 0.9375 * 0.5) / 1,
    # second moment (0.0625 * (0.05^2 + 0.95^2) + 0.9375 * 0.5^2) / 1
    assert r["M_G_pooled"] == pytest.approx(0.528125, abs=1e-12)
    assert r["sigma_G_pooled"] == pytest.approx(math.sqrt(0.2909375 - 0.528125 ** 2), abs=1e-12)
    # C_phi weighted by large-fragment mass per hit: w (1 - f_miss)(1 - f_pwl) = 0.0625 * 0.95
    # and 0.9375 * 0.5 * 1
    c0, c1 = 0.0625 * 0.95, 0.9375 * 0.5
    assert r["C_phi_pooled"] == pytest.approx((c0 * 1.75 + c1 * 1.2) / (c0 + c1), abs=1e-12)


def test_power_law_set_by_hand():
    recs, index = _study()
    t = study_tables(recs, index)
    r = _row(t["per_b"], 14.6, 0.0)
    assert r["q"] == pytest.approx(1.0, abs=1e-6) and r["q_fit_status"] == "ok"
    assert r["q_fit_n"] == 11
    assert r["M_G"] == pytest.approx(0.5, abs=1e-12)        # the one large fragment 6/12
    assert r["sigma_G"] == 0
    assert r["N_f"] == pytest.approx(0.5, abs=1e-12)        # 1 and 0 large fragments
    assert r["f_pwl"] == pytest.approx(18 / 24, abs=1e-12)
    assert r["M_r"] == pytest.approx(18 / 6, abs=1e-12)     # power-law / Gaussian mass
    assert r["ejecta_per_projectile"] == pytest.approx(0.75 * 12 / 6, abs=1e-12)
    assert r["C_phi"] == pytest.approx(3.0, abs=1e-12)      # only o0 has a large fragment
    # each leave-one-out set has 8 or 3 small fragments: too few to fit, so q's error is
    # undefined (not 0, which the q = 0 convention would give)
    assert math.isnan(r["q_err"])
    b = _row(t["b_averaged"], 14.6)
    assert b["b_grid"] == [0.0] and b["b_weights"] == [1.0]
    assert b["q"] == pytest.approx(1.0, abs=1e-6) and b["M_r"] == pytest.approx(3.0)


def test_capped_runs_are_left_out_and_counted():
    recs, index = _study()
    recs[0].extra = {"stop": "cap", "settled": False}
    t = study_tables(recs, index)
    assert t["capped_left_out"] == 1
    assert _row(t["per_b"], 0.229, 0.0)["n_collisions"] == 1


def test_publication_ring_weights_and_published_values():
    w = STUDY_RING_WEIGHTS
    # edges 0, 0.125, 0.375, 0.625, 0.8125, 0.9125, 1: w = e_(k+1)^2 - e_k^2
    expect = {0.0: 0.015625, 0.25: 0.125, 0.5: 0.25, 0.75: 0.26953125, 0.875: 0.1725,
              0.95: 0.16734375}
    for b, v in expect.items():
        assert w[b] == pytest.approx(v, abs=1e-15)
    pub = published_values()
    assert len(pub) == 72
    get = {(p["quantity"], p["energy_index"], p["phi_sigma_ini"]): p for p in pub}
    assert get[("M_G", 0, 0.122)]["value"] == 0.671 and get[("M_G", 8, 0.251)]["value"] == 0.359
    assert get[("C_phi", 8, 0.189)]["value"] == 1.395
    assert get[("C_phi", 3, 0.155)]["energy"] == 0.190


def test_tables_cli_on_exported_records(tmp_path):
    recs, index = _study()
    src = tmp_path / "slice"
    write_record_tables(recs, src)
    write_study_index(index, src / "study_index.csv")
    out = tmp_path / "out"
    assert main(["recipe-study", "tables", str(src), "--out", str(out), "--no-plots"]) == 0
    md = (out / "side_by_side.md").read_text()
    # M_G at E/(N E_br) = 0.229 for phi 0.155: ours 47/85 = 0.553 +- 0.184, published 0.620
    assert "0.553 ± 0.184 (4 coll., 2 b) / 0.620" in md
    # C_phi at the same velocity, printed against E/(N E_roll) = 0.337: published 0.944
    assert "1.265 ± 0.125 (4 coll., 2 b) / 0.944" in md
    assert (out / "per_b.csv").is_file() and (out / "b_averaged.csv").is_file()


def test_study_specs_expand_and_slices_are_subsets():
    full = expand_grid(study_spec("global"))
    assert len(full) == 4 * 9 * 6 * 6
    ids = {statepoint_id(s) for s in full}
    sl = expand_grid(study_spec("global", families=[0.155], energies=[0.229, 14.6],
                                b_over_bmax=[0], orientations=[0]))
    assert len(sl) == 2 and {statepoint_id(s) for s in sl} <= ids
    sp = sl[0]
    # orientation k collides the family's seeds k and k+1 (mod 6)
    assert [a["params"]["seed"] for a in sp["aggregates"]] == [0, 1]
    assert sp["extra"] == {"study": "pd09-global", "family": 0.155, "energy": 0.229}
    o5 = expand_grid(study_spec("global", families=[0.251], energies=[3.66], b_over_bmax=[0.95],
                                orientations=[5]))[0]
    assert [a["params"]["seed"] for a in o5["aggregates"]] == [5, 0]
    assert o5["aggregates"][0]["params"]["df"] == 2.3364
    with pytest.raises(CampaignError, match="not a node"):
        study_spec("global", energies=[1.0])


def test_local_spec_energies_and_projectile():
    sps = expand_grid(study_spec("local"))
    assert len(sps) == 4 * 6 * 6 * 6
    sp = [s for s in sps if s["extra"]["energy"] == 58.6][0]
    assert sp["aggregates"][1] == {"builder": "chain", "params": {"n": 1}}
    n1, n2 = sp["aggregates"][0]["params"]["n"], 1
    # E/(N_mu E_br) = E/(N E_br) N / N_mu
    assert sp["E_over_N_Ebr"] * (n1 + n2) ** 2 / (n1 * n2) == pytest.approx(58.6, rel=1e-12)


def test_shipped_specs_are_the_generator_output():
    import json

    from conftest import ROOT

    folder = ROOT / "inputs" / "recipe_study"
    assert json.loads((folder / "global.json").read_text()) == study_spec("global")
    assert json.loads((folder / "local.json").read_text()) == study_spec("local")
    for f in (0.122, 0.155, 0.189, 0.251):
        assert json.loads((folder / f"global_phi{f}.json").read_text()) == \
            study_spec("global", families=[f])


def test_campaign_folder_and_export_give_the_same_tables(tmp_path):
    """The study's own specs through Campaign.run (a scripted runner instead of LAMMPS): the
    index comes from the state points, and the exported compact tables give the same rows."""
    from dustagg.analysis.recipe_study import export_study_tables, load_study
    from dustagg.campaign.campaign import Campaign

    recs, _ = _study()
    by_cell = {(0.229 if r.run_id.startswith("a") else 14.6, r.b_over_bmax, r.orientation_seed): r
               for r in recs}
    spec = study_spec("global", families=[FAM], energies=[0.229, 14.6], b_over_bmax=[0, 0.5],
                      orientations=[0, 1])
    sps = [sp for sp in expand_grid(spec)
           if (sp["extra"]["energy"], sp["b_over_bmax"], sp["orientation_seed"]) in by_cell]
    assert len(sps) == 6

    def runner(run_dir, sp, progress):
        r = by_cell[(sp["extra"]["energy"], sp["b_over_bmax"], sp["orientation_seed"])]
        return CollisionRecord.from_dict({**r.to_dict(), "run_id": run_dir.name})

    root = tmp_path / "camp"
    assert not Campaign(root).run(sps, runner).failed
    records, index, notes = load_study([root])
    assert len(records) == 6 and not notes
    direct = study_tables(records, index)
    export_study_tables([root], tmp_path / "exp")
    again = study_tables(*load_study([tmp_path / "exp"])[:2])
    for a, b in zip(direct["b_averaged"], again["b_averaged"]):
        assert a["M_G"] == b["M_G"] and a["C_phi"] == b["C_phi"] and a["q"] == b["q"]
    assert _row(direct["b_averaged"], 0.229)["M_G"] == pytest.approx(47 / 85, abs=1e-12)


def test_study_recipe_from_the_tables(tmp_path):
    from dustagg.analysis.recipe import Recipe
    from dustagg.analysis.recipe_study import study_recipe

    recs, index = _study()
    rec = study_recipe(study_tables(recs, index))
    path = rec.save(tmp_path / "recipe.json")
    back = Recipe.load(path)
    nodes = back.nodes("global", "fragmentation")
    assert [a["name"] for a in nodes["axes"]] == ["E_over_N_Ebr", "phi_sigma"]
    assert nodes["axes"][1]["values"].tolist() == pytest.approx([0.11])   # the family's phi
    assert nodes["parameters"]["M_G"][0, 0] == pytest.approx(47 / 85, abs=1e-12)
    assert nodes["parameters"]["q"][1, 0] == pytest.approx(1.0, abs=1e-6)
    assert back.provenance["complete"] is False and back.provenance["n_collisions"] == 6


def _local_study():
    """The global hand-made study plus a local one: a 20-monomer target (phi 0.10) hit by one
    monomer at E/(N_mu E_br) = 0.92 (it sticks) and 3.66 (three monomers ejected)."""
    recs, index = _study()
    for rid, energy, sizes, phi in (("l1", 0.92, [21], 0.11), ("l2", 3.66, [18, 1, 1, 1], 0.12)):
        # E = eps N_mu E_br = (energy 20/21^2) N E_br
        recs.append(_rec(rid, sizes, 0.0, 0, energy * 20 / 21 ** 2, 0.10, [phi], n2=1, phi2=1.0))
        index[rid] = {"run_id": rid, "study": "pd09-local", "family": 0.10, "energy": energy,
                      "b_over_bmax": 0.0, "orientation_seed": 0}
    return recs, index


def test_study_recipe_has_the_local_tables(tmp_path):
    """study_recipe takes the local study's rows into the recipe's local regime: energy axis
    E/(N_mu E_br), the target's phi_sigma, f_pwl as ejecta per reduced mass (3 ejected monomers
    / m_mu = 20/21: 3.15); local=False leaves them out, local=True without rows is an error; the
    `recipe-study recipe` command builds the same file from the tables.json of two folders."""
    from dustagg.analysis._errors import AnalysisError
    from dustagg.analysis.recipe import Recipe
    from dustagg.analysis.recipe_study import recipe_from_tables, study_recipe

    recs, index = _local_study()
    t = study_tables(recs, index)
    loc = [r for r in t["b_averaged"] if r["study"] == "pd09-local"]
    assert [r["ejecta_per_projectile"] for r in loc] == pytest.approx([0.0, 3.0], abs=1e-12)
    rec = study_recipe(t)
    assert rec.local_ejecta == "m_mu" and set(rec.regimes) == {"global", "local"}
    back = Recipe.load(rec.save(tmp_path / "recipe.json"))
    nodes = back.nodes("local", "fragmentation")
    assert [a["name"] for a in nodes["axes"]] == ["E_over_Nmu_Ebr", "phi_sigma"]
    assert nodes["axes"][0]["values"].tolist() == pytest.approx([0.92, 3.66], rel=1e-12)
    assert nodes["axes"][1]["values"].tolist() == pytest.approx([0.10])
    assert nodes["parameters"]["f_pwl"][:, 0].tolist() == pytest.approx([0.0, 3.15], abs=1e-12)
    comp = back.nodes("local", "compaction")
    assert comp["axes"][0]["name"] == "E_over_N_Eroll"
    assert comp["parameters"]["C_phi"][:, 0].tolist() == pytest.approx(
        [r["C_phi"] for r in loc], abs=1e-12)
    assert sorted({c["regime"] for c in back.provenance["cells"]}) == ["global", "local"]
    assert back.provenance["local_study"] == "pd09-local"
    assert back.provenance["n_collisions"] == 8
    assert set(study_recipe(t, local=False).regimes) == {"global"}
    with pytest.raises(AnalysisError, match="no rows of study 'pd09-local'"):
        study_recipe(study_tables(*_study()), local=True)
    # from two tables folders, as the shipped recipe is made
    for name, study in (("g", "pd09-global"), ("l", "pd09-local")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "tables.json").write_text(json.dumps(
            json_safe({"b_averaged": [r for r in t["b_averaged"] if r["study"] == study]})))
    assert main(["recipe-study", "recipe", str(tmp_path / "g"), str(tmp_path / "l"),
                 "--out", str(tmp_path / "two.json")]) == 0
    assert Recipe.load(tmp_path / "two.json").to_dict()["regimes"] == back.to_dict()["regimes"]
    with pytest.raises(AnalysisError, match="more than one source"):
        recipe_from_tables([tmp_path / "g", tmp_path / "g"], tmp_path / "dup.json")
    assert not (tmp_path / "dup.json").exists()


def test_misses_as_fragments_by_hand():
    recs, index = _study()
    t = study_tables(recs, index, misses_as_fragments=True)
    r = _row(t["per_b"], 0.229, 0.5)
    # the miss (two fragments 10/20) joins the bounce (10/20, 10/20): M_G = 0.5, f_miss = 0
    assert r["f_miss"] == 0 and r["n_hits"] == 2 and r["M_G"] == pytest.approx(0.5)
    # b-averaged with w = 0.0625, 0.9375: 0.0625 * 0.95 + 0.9375 * 0.5
    b = _row(t["b_averaged"], 0.229)
    assert b["M_G"] == pytest.approx(0.0625 * 0.95 + 0.9375 * 0.5, abs=1e-12)
    assert t["misses_as_fragments"] is True


def test_geometric_miss_fractions_from_the_placement():
    from dustagg.campaign.recipe_study import geometric_miss_fractions

    fr = geometric_miss_fractions("global", families=[0.155], b_over_bmax=[0, 0.95],
                                  orientations=[0])
    # head-on always meets; at b = 0.95 b_max the tree-like pair of seeds 0, 1 misses (as the
    # slice's run did, docs/recipe-study.md)
    assert fr == {0.155: {0.0: 0.0, 0.95: 1.0}}


def test_code_versions_are_recorded_and_counted(tmp_path):
    """The runner's records name the code that made them (plugin.code_version: this checkout's
    commit and the loaded plugin's hash); the study's cost table counts them per cell and
    records without one are counted as 'unrecorded', so a grid of mixed versions says so."""
    import subprocess

    from dustagg.analysis.recipe_study import code_versions, study_cost
    from dustagg.plugin import code_version, plugin_file

    v = code_version()
    head = subprocess.run(["git", "-C", str(plugin_file().parent), "rev-parse", "HEAD"],
                          capture_output=True, text=True).stdout.strip() or None
    assert v["git_commit"] == head
    assert v["plugin_sha256"] is not None and len(v["plugin_sha256"]) == 16
    recs, index = _study()
    a = CollisionRecord.from_dict({**recs[0].to_dict(), "extra": {
        **recs[0].extra, "code": {**v, "git_commit": "0123456789abcdef", "git_dirty": True}}})
    counts = code_versions([a] + recs[1:])
    assert counts == {"unrecorded": 5, f"0123456789+dirty/{v['plugin_sha256']}": 1}
    cost = study_cost([a] + recs[1:], index)
    assert sum(sum(c["code"].values()) for c in cost) == 6
    assert [c["code"] for c in cost if c["energy"] == 0.229][0]["unrecorded"] == 3


def test_rerun_comparison_reports_what_moved(tmp_path, capsys):
    """benchmarks/recipe_rerun_compare.py: the shipped records against themselves are the same
    collision by collision and in the tables; a record whose outcome changed is named with
    both outcomes, and a state point the shipped study lacks is refused."""
    import csv
    import runpy
    import shutil
    import sys

    from conftest import ROOT

    grid = ROOT / "data" / "recipe-study" / "grid"
    script = str(ROOT / "benchmarks" / "recipe_rerun_compare.py")

    def run(*args):
        argv, sys.argv = sys.argv, [script, *map(str, args)]
        try:
            runpy.run_path(script, run_name="__main__")
        finally:
            sys.argv = argv
        return capsys.readouterr().out

    out = run(grid, grid / "records", grid / "tables")
    assert "same outcome (largest fraction, fragments >= 4, C_phi) 729/729" in out
    assert "s)" in out and "+0.0s" in out
    new = tmp_path / "records"
    shutil.copytree(grid / "records", new)
    rows = list(csv.DictReader(open(new / "collisions.csv")))
    hit = next(r for r in rows if r["stop"] == "settled" and float(r["largest_fraction"]) < 1)
    hit["largest_fraction"] = "0.123456"
    with open(new / "collisions.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    out = run(grid, new, grid / "tables")
    assert "same outcome (largest fraction, fragments >= 4, C_phi) 728/729" in out
    assert f"{hit['run_id'][:8]}" in out and "-> 0.1235" in out
    rows[0]["run_id"] = "f" * 32
    with open(new / "collisions.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    with pytest.raises(SystemExit, match="not the same state points"):
        run(grid, new, grid / "tables")
