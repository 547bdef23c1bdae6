"""The stop criterion of collision campaigns on constructed fragment configurations
(dustagg.campaign.settle) and the validation of its numerical keys; no LAMMPS needed."""

import numpy as np
import pytest

from dustagg.campaign import StatePointError
from dustagg.campaign.lammps_runner import StopCriterion, numerical_parameters
from dustagg.campaign.settle import (FragmentView, approach_speed, assess_encounters,
                                     big_partition_change, fragment_view, predict_encounters)

R0 = 0.6e-6


def two_blobs(d, v_rel, offset=0.0, n=(1, 1)):
    """Two 'fragments' given directly by centre, velocity and enclosing radius R0 * n^(1/2)."""
    X = np.array([[0.0, 0.0, 0.0], [d, offset, 0.0]])
    V = np.array([[0.0, 0.0, 0.0], [v_rel, 0.0, 0.0]])
    sizes = np.asarray(n)
    return FragmentView(np.array([0, 1]), sizes, sizes.astype(float), X, V, R0 * np.ones(2))


def test_receding_pair_never_meets():
    fv = two_blobs(10 * R0, +0.1)  # b moves away along +x
    a, b, t = predict_encounters(fv)
    assert len(t) == 0


def test_drifting_together_meets_at_the_analytic_time():
    d, v = 10 * R0, -0.05  # closing at 5 cm/s
    a, b, t = predict_encounters(two_blobs(d, v))
    assert list(zip(a, b)) == [(0, 1)]
    assert t[0] / ((d - 2 * R0) / abs(v)) == pytest.approx(1.0, abs=1e-12)
    # off-axis: closest approach 1.5 R0 < 2 R0: meets when |dx + dv t| = 2 R0
    off = 1.5 * R0
    a, b, t = predict_encounters(two_blobs(d, v, offset=off))
    expect = (d - np.sqrt((2 * R0) ** 2 - off ** 2)) / abs(v)
    assert t[0] / expect == pytest.approx(1.0, abs=1e-12)
    # passing by: closest approach 2.5 R0 > 2 R0
    assert len(predict_encounters(two_blobs(d, v, offset=2.5 * R0))[2]) == 0


def test_overlapping_spheres_approaching_meet_now_receding_do_not():
    assert predict_encounters(two_blobs(1.5 * R0, -0.01))[2].tolist() == [0.0]
    assert len(predict_encounters(two_blobs(1.5 * R0, +0.01))[2]) == 0


def test_meeting_after_the_horizon_is_counted_apart_and_flagged():
    d, v = 10 * R0, -0.05
    t_meet = (d - 2 * R0) / abs(v)
    # two big fragments (q = 4): within the horizon they block the stop
    rep = assess_encounters(two_blobs(d, v, n=(10, 8)), horizon=2 * t_meet, q=4)
    assert rep.big_meet and rep.busy.tolist() == [True, True] and rep.late["pairs"] == 0
    # the same pair meeting only after the horizon: not blocking, flagged as late
    rep = assess_encounters(two_blobs(d, v, n=(10, 8)), horizon=0.5 * t_meet, q=4)
    assert not rep.big_meet and rep.busy.tolist() == [False, False]
    assert rep.late["pairs"] == 1 and rep.late["big_pairs"] == 1
    assert rep.late["first_time_s"] / t_meet == pytest.approx(1.0, abs=1e-12)
    # a monomer re-accreting within the horizon: counted as pending accretion, no big meet
    rep = assess_encounters(two_blobs(d, v, n=(10, 1)), horizon=2 * t_meet, q=4)
    assert not rep.big_meet and rep.pending_accretion == 1


def test_encounter_with_a_removed_fragment_is_reported():
    fv = two_blobs(30 * R0, +0.1, n=(10, 1))  # the two in the run recede
    # a removed monomer 5 R0 in front of fragment 0, coming back at 1 cm/s
    ghosts = (np.array([[-5 * R0, 0, 0]]), np.array([[0.01, 0, 0]]), np.array([R0]),
              np.array([1]))
    rep = assess_encounters(fv, horizon=1e-2, q=4, ghosts=ghosts)
    assert rep.removed_encounters == 1 and rep.busy.tolist() == [True, False]
    assert rep.pending_accretion == 0 and not rep.big_meet


def test_fragment_view_from_atoms():
    # fragment A: three touching monomers; fragment B: one monomer, moving
    x = np.array([[0, 0, 0], [2 * R0, 0, 0], [4 * R0, 0, 0], [20 * R0, 0, 0]], dtype=float)
    v = np.array([[1, 0, 0], [1, 0, 0], [1, 0, 0], [-2, 0, 0]], dtype=float)
    r = np.full(4, R0)
    fv = fragment_view([1, 2, 3, 4], [[1, 2], [2, 3]], x, v, r ** 3, r)
    assert fv.sizes.tolist() == [3, 1]
    assert fv.X[0] / R0 == pytest.approx([2, 0, 0], abs=1e-12)
    assert fv.V[0] == pytest.approx([1, 0, 0], abs=1e-12)
    assert fv.R[0] / R0 == pytest.approx(3.0, abs=1e-12)  # 2 R0 from the centre + r
    a, b, t = predict_encounters(fv)
    assert t[0] / ((18 * R0 - 4 * R0) / 3.0) == pytest.approx(1.0, abs=1e-12)


def test_big_partition_change_merger_split_and_accretion():
    q = 3
    # 0: big (atoms 0-3), 1: big (4-6), 2 and 3: monomers (7, 8)
    prev = np.array([0, 0, 0, 0, 1, 1, 1, 2, 3])
    ps = np.array([4, 3, 1, 1])
    # monomer 7 re-accretes to big fragment 0: not a change of the big partition
    now = np.array([0, 0, 0, 0, 1, 1, 1, 0, 2])
    assert big_partition_change(prev, now, ps, np.array([5, 3, 1]), q) == (False, 1)
    # the two big fragments merge
    now = np.array([0, 0, 0, 0, 0, 0, 0, 1, 2])
    assert big_partition_change(prev, now, ps, np.array([7, 1, 1]), q) == (True, 0)
    # big fragment 0 splits in two pieces of 2 (small): 4 monomers exchanged, no big change
    now = np.array([1, 1, 2, 2, 0, 0, 0, 3, 4])
    assert big_partition_change(prev, now, ps, np.array([3, 2, 2, 1, 1]), q) == (False, 4)
    # big fragment 0 splits into 3 + 1 with q = 3: the 3 stay big, 1 exchanged
    now = np.array([0, 0, 0, 3, 1, 1, 1, 2, 4])
    assert big_partition_change(prev, now, ps, np.array([3, 3, 1, 1, 1]), q) == (False, 1)
    # a split into two big pieces is a change
    prev2 = np.array([0] * 6)
    now2 = np.array([0, 0, 0, 1, 1, 1])
    assert big_partition_change(prev2, now2, [6], [3, 3], q) == (True, 0)


def test_approach_speed_only_of_pairs_that_can_meet():
    r = np.full(2, R0)
    chunk = 1e-7
    # closing at 2 m/s from a gap of 0.1 um: meets within 1e-7 s
    x = np.array([[0, 0, 0], [2 * R0 + 1e-7, 0, 0]])
    v = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    assert approach_speed(x, v, r, [], chunk) == pytest.approx(2.0, abs=1e-12)
    # the same pair in contact does not count
    assert approach_speed(x, v, r, [[0, 1]], chunk) == 0.0
    # receding fast from farther than r0: cannot meet
    x2 = np.array([[0, 0, 0], [4 * R0, 0, 0]])
    assert approach_speed(x2, -v, r, [], chunk) == 0.0
    # closing but too far to meet within the time
    x3 = np.array([[0, 0, 0], [2 * R0 + 1e-5, 0, 0]])
    assert approach_speed(x3, v, r, [], chunk) == 0.0


def _num(**kw):
    return {"numerical": kw}


@pytest.mark.parametrize("key,value,rule", [
    ("horizon_crossings", 0, "must be a number in (0, 1000]"),
    ("horizon_crossings", float("inf"), "must be a number in (0, 1000]"),
    ("horizon_crossings", "long", "must be a number in (0, 1000]"),
    ("quiet_min_monomers", 0, "integer >= 1"),
    ("quiet_min_monomers", 2.5, "integer >= 1"),
    ("accretion_tol", -0.1, "[0, 0.5)"),
    ("structure_tol", 0, "(0, 1)"),
    ("structure_tol", 1.5, "(0, 1)"),
    ("accretion_tol", 0.5, "[0, 0.5)"),
    ("remove", "yes", "'on' or 'off'"),
    ("adapt_dt", 1, "'on' or 'off'"),
])
def test_bad_criterion_values_name_key_value_and_rule(key, value, rule):
    with pytest.raises(StatePointError) as e:
        numerical_parameters(_num(**{key: value}))
    msg = str(e.value)
    assert f"numerical.{key} = {value!r}" in msg and rule in msg


def test_contradicting_criterion_options_are_rejected():
    with pytest.raises(StatePointError, match=r"numerical.accretion_tol = 0.01 contradicts "
                                              r"settle_on = 'contacts'"):
        numerical_parameters(_num(settle_on="contacts", accretion_tol=0.01))
    with pytest.raises(StatePointError, match=r"numerical.quiet_min_monomers = 2 contradicts"):
        numerical_parameters(_num(settle_on="contacts", quiet_min_monomers=2))
    with pytest.raises(StatePointError, match=r"numerical.check_periods = 50 must be <= "
                                              r"settle_periods = 40"):
        numerical_parameters(_num(check_periods=50, settle_periods=40))
    # contacts mode alone is fine and means every fragment counts, no tolerance
    num = numerical_parameters(_num(settle_on="contacts"))
    c = StopCriterion.from_numerical(num, period=1e-8, r_out_sum=1e-5, dv=1.0)
    assert c.quiet_min_monomers == 1 and c.accretion_tol == 0.0


def test_criterion_times_from_periods_and_crossings():
    num = numerical_parameters(_num(check_periods=10, settle_periods=100,
                                    horizon_crossings=3.0))
    c = StopCriterion.from_numerical(num, period=2e-8, r_out_sum=1e-5, dv=2.0)
    assert c.chunk_time / 2e-7 == pytest.approx(1.0, abs=1e-12)
    assert c.settle_time / 2e-6 == pytest.approx(1.0, abs=1e-12)
    assert c.horizon_time / (3 * 1e-5 / 2.0) == pytest.approx(1.0, abs=1e-12)
    # cap: 3 crossings + horizon + 20 settle windows + 4 chunks
    expect = 3 * 5e-6 + 1.5e-5 + 20 * 2e-6 + 8e-7
    assert c.max_time / expect == pytest.approx(1.0, abs=1e-12)


# ---- campaign rough edges (issue 14) -------------------------------------------------------
def _sp(**agg2):
    return {"aggregates": [{"builder": "bpca", "params": {"n": 20, "seed": 1}}, agg2],
            "material": "silica", "E_br_convention": "a", "orientation_seed": 1,
            "b_over_bmax": 0.1, "dv": 1.0}


@pytest.mark.parametrize("agg,where,rule", [
    ({"builder": "bcca", "params": {"n": 30}}, "aggregates[1].params.n = 30",
     "must be a power of two"),
    ({"builder": "nope", "params": {}}, "aggregates[1].builder = 'nope'", "is not a builder"),
    ({"builder": "bpca", "params": {"n": 0}}, "aggregates[1].params.n = 0", "integer >= 1"),
    ({"builder": "bpca", "params": {"n": 10, "sed": 3}}, "aggregates[1].params =",
     "do not fit builder 'bpca'"),
])
def test_builder_parameters_are_checked_with_the_spec(agg, where, rule):
    from dustagg.campaign.statepoint import validate_statepoint

    with pytest.raises(StatePointError) as e:
        validate_statepoint(_sp(**agg))
    assert where in str(e.value) and rule in str(e.value)


def test_status_of_a_missing_folder_is_an_error_and_creates_nothing(tmp_path):
    from dustagg.campaign import CampaignError
    from dustagg.campaign.cli import status_lines

    with pytest.raises(CampaignError, match="is not a campaign folder"):
        status_lines(tmp_path / "typo")
    assert not (tmp_path / "typo").exists()


def test_one_corrupt_record_is_reported_and_the_rest_go_on(tmp_path):
    from dustagg.analysis import Fragments, record_from_fragments
    from dustagg.campaign import Campaign
    from dustagg.campaign.cli import status_lines

    def runner(run_dir, sp, progress):  # a record without a simulation (analysis only)
        frag = Fragments().compute([1, 2, 3], [[1, 2]])
        return record_from_fragments(
            frag, run_id=run_dir.name, material="silica", E_br_convention="a", N1=2, N2=1,
            phi_sigma_1=None, phi_sigma_2=None, b_over_bmax=sp["b_over_bmax"], dv=1.0,
            orientation_seed=1, miss=False, dissipated={}, extra={"stop": "settled"})

    camp = Campaign(tmp_path)
    sps = [dict(_sp(builder="bpca", params={"n": 20, "seed": 2}), b_over_bmax=b)
           for b in (0.1, 0.2)]
    assert not camp.run(sps, runner).failed
    bad = camp.runs()[0]
    bad.result_file.write_text("{truncated")
    lines = status_lines(tmp_path)
    assert any("UNREADABLE" in ln and bad.id[:12] in ln for ln in lines)
    assert "unreadable 1" in lines[0]
    errors = []
    assert len(camp.records(errors=errors)) == 1 and errors[0][0] == bad.id
    s = camp.run(sps, runner)  # the corrupt one is reported, the other is skipped as done
    assert s.failed == [bad.id] and len(s.skipped_done) == 1


def test_overlapping_spheres_without_a_monomer_on_course_are_late():
    """Two rods (5 monomers each) side by side: the enclosing spheres overlap and the rods
    drift together at 1 mm/s, but the closest monomers are 2 r0 apart: no monomer can touch
    before gap / (|dV| + spin terms) = 2 r0 / 1 mm/s."""
    rod = np.array([[2 * R0 * k, 0.0, 0.0] for k in range(5)])
    x = np.vstack([rod, rod + [0.0, 4 * R0, 0.0]])
    v = np.zeros((10, 3))
    v[5:, 1] = -1e-3
    r = np.full(10, R0)
    pairs = [[i, i + 1] for i in range(1, 5)] + [[i, i + 1] for i in range(6, 10)]
    fv = fragment_view(np.arange(1, 11), pairs, x, v, r ** 3, r)
    assert fv.W == pytest.approx(np.zeros((2, 3)), abs=1e-12)
    a, b, t = predict_encounters(fv)
    assert t.tolist() == [0.0]  # the spheres overlap and approach
    t_bound = 2 * R0 / 1e-3
    from dustagg.campaign.settle import earliest_contact_bound

    assert earliest_contact_bound(fv, 0, 1) / t_bound == pytest.approx(1.0, abs=1e-9)
    rep = assess_encounters(fv, horizon=0.5 * t_bound, q=4)
    assert not rep.big_meet and rep.late["big_pairs"] == 1
    assert assess_encounters(fv, horizon=2 * t_bound, q=4).big_meet
    # the same rods spinning: the bound shrinks by the points' rotation speed
    w = 10.0  # rad/s about z, rod 0 only
    X0 = x[:5].mean(0)
    v[:5] = np.cross([0, 0, w], x[:5] - X0)
    fv = fragment_view(np.arange(1, 11), pairs, x, v, r ** 3, r)
    assert fv.W[0] == pytest.approx([0, 0, w], abs=1e-9)
    rho = np.linalg.norm(x[:5] - X0, axis=1)
    expect = np.min(2 * R0 / (1e-3 + w * rho))
    assert earliest_contact_bound(fv, 0, 1) / expect == pytest.approx(1.0, abs=1e-9)


def test_reach_growing_spheres_analytic_times():
    from dustagg.campaign.settle import predict_reach

    X = np.array([[0.0, 0, 0], [10 * R0, 0, 0]])
    R = np.array([R0, R0])
    # receding at 0.1 m/s, but fragment 0's pieces may fly at up to 0.3 m/s: reached when
    # 10 R0 + 0.1 t = 2 R0 + 0.3 t is impossible (gap grows), when 8 R0 = 0.2 t (t = 40 R0)
    a, b, t = predict_reach(X, np.array([[0, 0, 0], [0.1, 0, 0]]), R, [0.3, 0.0], 1.0)
    assert a.tolist() == [0] and b.tolist() == [1]
    assert t[0] / (40 * R0) == pytest.approx(1, rel=1e-9)
    # a horizon shorter than that: not reached
    assert len(predict_reach(X, np.array([[0, 0, 0], [0.1, 0, 0]]), R, [0.3, 0.0], 30 * R0)[0]) == 0
    # no internal motion: the straight-path answer (approaching at 0.1 m/s: t = 80 R0)
    a, b, t = predict_reach(X, np.array([[0, 0, 0], [-0.1, 0, 0]]), R, [0, 0], 1.0)
    assert t[0] / (80 * R0) == pytest.approx(1, rel=1e-9)
    # receding faster than the spheres grow: never
    assert len(predict_reach(X, np.array([[0, 0, 0], [0.5, 0, 0]]), R, [0.3, 0.1], 1.0)[0]) == 0
    # overlapping now: t = 0
    assert predict_reach(X[:1].repeat(2, 0), np.zeros((2, 3)), R, [0, 0], 1.0)[2].tolist() == [0.0]


def test_a_monomer_that_a_vibrating_fragment_can_reach_stays_in_the_run():
    # a big fragment and a monomer receding from it at 0.05 m/s: straight paths never meet,
    # but the fragment's monomers move at up to 0.2 m/s relative to its centre
    fv = two_blobs(6 * R0, +0.05, n=(10, 1))
    fv.U = np.array([0.2, 0.0])
    h = 1e-3
    assert assess_encounters(fv, horizon=h, q=4).busy.tolist() == [False, False]
    rep = assess_encounters(fv, horizon=h, q=4, reach=True)
    assert rep.busy.tolist() == [True, True]
    # what blocks the stop is unchanged (no straight-path encounter, nothing pending)
    assert not rep.big_meet and rep.pending_accretion == 0
    # a removed fragment whose grown sphere reaches a monomer in the run keeps it there
    fv = two_blobs(100 * R0, +0.05, n=(10, 1))
    ghosts = (np.array([[100 * R0, 5 * R0, 0]]), np.array([[0.05, 0, 0]]), np.array([R0]),
              np.array([3]), np.array([0.1]))
    assert assess_encounters(fv, horizon=h, q=4, ghosts=ghosts, reach=True).busy.tolist() == \
        [False, True]


def test_removal_rule_values_and_contradiction():
    assert numerical_parameters({"numerical": {}})["removal_rule"] == "reach"
    with pytest.raises(StatePointError, match=r"removal_rule = 'x' must be 'reach' or 'paths'"):
        numerical_parameters({"numerical": {"removal_rule": "x"}})
    with pytest.raises(StatePointError, match=r"removal_rule = 'paths' contradicts remove = 'off'"):
        numerical_parameters({"numerical": {"removal_rule": "paths", "remove": "off"}})


def test_reach_covers_a_collision_between_two_fragments_in_the_run():
    # monomer 2 (removal candidate) receding slowly from monomer 1; monomer 0 is about to hit
    # monomer 1 at 2 m/s, which can send monomer 1 off towards 2 at up to that speed
    X = np.array([[-8 * R0, 0, 0], [0.0, 0, 0], [6 * R0, 3 * R0, 0]])  # 0 passes 2 by
    V = np.array([[2.0, 0, 0], [0.0, 0, 0], [0.01, 0, 0]])
    fv = FragmentView(np.arange(3), np.ones(3, dtype=int), np.ones(3), X, V, R0 * np.ones(3),
                      U=np.zeros(3))
    h = 20 * R0 / 2.0
    # straight paths: 2 meets nothing (0 and 1 meet each other)
    assert assess_encounters(fv, horizon=h, q=4).busy.tolist() == [True, True, False]
    # reach: 1's velocity may become 0's, so 2 stays
    assert assess_encounters(fv, horizon=h, q=4, reach=True).busy.tolist() == [True, True, True]


def test_two_small_fragments_making_a_big_one_hold_up_the_stop():
    d, v = 10 * R0, -0.05
    t_meet = (d - 2 * R0) / abs(v)
    assert assess_encounters(two_blobs(d, v, n=(3, 1)), horizon=2 * t_meet, q=4).big_meet
    assert not assess_encounters(two_blobs(d, v, n=(2, 1)), horizon=2 * t_meet, q=4).big_meet


def test_overlapping_receding_spheres_of_a_spinning_dimer_are_an_encounter():
    """Two dimers whose spheres overlap while their centres recede at 1 mm/s (gap 0.5 r0):
    dimer 0 spins at 1e4 rad/s about z, so within about 1.2e-4 s its monomers swing to within
    1.9 r0 of dimer 1's centres; 2 + 2 monomers would make a fragment of 4: the stop waits.
    Not spinning, the receding pair never touches (rigid motion sampled over the horizon)."""
    from dustagg.campaign.settle import rigid_encounter_time

    x = np.array([[-R0, 0, 0], [R0, 0, 0], [-R0, 2.5 * R0, 0], [R0, 2.5 * R0, 0]])
    v = np.zeros((4, 3))
    v[:2] = np.cross([0, 0, 1e4], x[:2])
    v[2:, 1] = 1e-3
    r = np.full(4, R0)
    fv = fragment_view(np.arange(1, 5), [[1, 2], [3, 4]], x, v, r ** 3, r)
    assert len(predict_encounters(fv)[0]) == 0  # the spheres "separate"
    t = rigid_encounter_time(fv, 0, 1, 1e-3)
    assert 0.3e-4 < t < 1.3e-4
    rep = assess_encounters(fv, horizon=1e-3, q=4)
    assert rep.big_meet and rep.pending_accretion == 4
    v[:2] = 0.0
    fv = fragment_view(np.arange(1, 5), [[1, 2], [3, 4]], x, v, r ** 3, r)
    assert rigid_encounter_time(fv, 0, 1, 1e-3) == np.inf
    assert not assess_encounters(fv, horizon=1e-3, q=4).big_meet


def test_receding_pair_that_never_touches_is_no_late_encounter():
    # the dimers of the spinning test without spin: no encounter at all, nothing late
    x = np.array([[-R0, 0, 0], [R0, 0, 0], [-R0, 2.5 * R0, 0], [R0, 2.5 * R0, 0]])
    v = np.zeros((4, 3))
    v[2:, 1] = 1e-3
    r = np.full(4, R0)
    fv = fragment_view(np.arange(1, 5), [[1, 2], [3, 4]], x, v, r ** 3, r)
    rep = assess_encounters(fv, horizon=1e-3, q=4)
    assert rep.late["pairs"] == 0 and rep.late["first_time_s"] is None


def _dimers(v1, spin0=0.0, dy=3.0):
    """Two dimers along x (enclosing spheres 2 r0 each), dimer 1 at y = dy r0 moving at v1,
    dimer 0 spinning at spin0 rad/s about z."""
    x = np.array([[-R0, 0, 0], [R0, 0, 0], [-R0, dy * R0, 0], [R0, dy * R0, 0]])
    v = np.zeros((4, 3))
    v[:2] = np.cross([0, 0, spin0], x[:2])
    v[2:] = v1
    r = np.full(4, R0)
    return fragment_view(np.arange(1, 5), [[1, 2], [3, 4]], x, v, r ** 3, r)


def test_small_pairs_held_longer_than_a_horizon_are_decided_by_their_rigid_motion():
    """Dimer 1 slides past dimer 0 along x at 1 mm/s, 3 r0 apart in y: the spheres overlap and
    do not recede, the speed bound allows a touch after r0 / 1 mm/s, but the monomers stay r0
    apart. 2 + 2 monomers would make a fragment of 4 (q = 4), so the pair is reported as held
    and holds up the stop, until the runner says the prediction has held for longer than a
    horizon (``overdue``): then the rigid motion decides, and this pair meets nothing (late,
    without a time). Moving towards dimer 0 (-y) the rigid motion touches and the stop waits
    even when overdue."""
    horizon = 1e-2
    fv = _dimers([1e-3, 0.0, 0.0])
    assert predict_encounters(fv)[2].tolist() == [0.0]
    rep = assess_encounters(fv, horizon=horizon, q=4)
    assert rep.big_meet and rep.held_small == [(0, 1)]
    rep = assess_encounters(fv, horizon=horizon, q=4, overdue=lambda i, j: True)
    assert not rep.big_meet and rep.held_small == [(0, 1)] and rep.pending_accretion == 0
    assert rep.late["pairs"] == 1 and rep.late["first_time_s"] is None
    # at checks where no stop can happen the rigid test is skipped
    assert assess_encounters(fv, horizon=horizon, q=4, receding=False,
                             overdue=lambda i, j: True).big_meet
    # two big fragments (q = 2) are never decided so: the conservative prediction holds
    assert assess_encounters(fv, horizon=horizon, q=2, overdue=lambda i, j: True).big_meet
    fv = _dimers([0.0, -1e-3, 0.0])
    rep = assess_encounters(fv, horizon=horizon, q=4, overdue=lambda i, j: True)
    assert rep.big_meet and rep.pending_accretion == 4


def test_entangled_big_fragments_are_followed_until_their_spheres_separate():
    """Two dimers (q = 2: both big) whose spheres overlap while their centres recede at 1 mm/s,
    2.5 r0 apart; dimer 0 spins at 1e4 rad/s and swings into dimer 1 after 3e-5 - 1.3e-4 s
    (test_overlapping_receding_spheres_of_a_spinning_dimer_are_an_encounter). With a horizon of
    2e-5 s that touch lies beyond it, but the spheres keep overlapping for (4 - 2.5) r0 / 1 mm/s
    = 9e-4 s: the rigid motion is followed for min(9e-4, ENTANGLED_HORIZONS x 2e-5 s) and the
    touch counts. With a horizon of 2e-6 s the look-ahead (2e-5 s) ends before the touch: no
    encounter. Two small dimers (q = 4) keep the horizon."""
    from dustagg.campaign.settle import ENTANGLED_HORIZONS

    fv = _dimers([0.0, 1e-3, 0.0], spin0=1e4, dy=2.5)
    assert len(predict_encounters(fv)[0]) == 0  # the spheres "separate"
    assert ENTANGLED_HORIZONS * 2e-5 > 1.3e-4 and ENTANGLED_HORIZONS * 2e-6 < 3e-5
    assert assess_encounters(fv, horizon=2e-5, q=2).big_meet
    assert not assess_encounters(fv, horizon=2e-6, q=2).big_meet
    rep = assess_encounters(fv, horizon=2e-5, q=4)
    assert not rep.big_meet and rep.pending_accretion == 0
