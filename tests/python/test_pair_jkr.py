"""pair jkr/dt in the real LAMMPS: the analytic key points of contact-model.md sections 1-3."""

import math

import numpy as np
import pytest

from dustagg import scenes
from dustagg.decks import run_deck

SILICA = dict(gamma=0.025, E=5.4e10, nu=0.17)


def scales(radius=0.6e-6, pair=True, gamma=0.025, E=5.4e10, nu=0.17, density=2650.0):
    R = radius / 2 if pair else radius
    estar = E / (2 * (1 - nu**2))
    a0 = (9 * math.pi * gamma * R**2 / estar) ** (1 / 3)
    m = 4 / 3 * math.pi * radius**3 * density
    mu = m / 2 if pair else m
    kn = 1.2 * (9 * math.pi * gamma * R**2 * estar**2) ** (1 / 3)
    return dict(R=R, a0=a0, Fc=3 * math.pi * gamma * R, delta0=a0**2 / (3 * R),
                deltac=a0**2 / (2 * 6 ** (1 / 3) * R), kn=kn, mu=mu,
                T=2 * math.pi * math.sqrt(mu / kn))


def test_pulloff_quasistatic(tmp_path):
    out = tmp_path / "pulloff.dat"
    run_deck("pair_pulloff.in", {"out": out, "nsteps": 20000}).close()
    d = np.loadtxt(out)
    s = scales()
    delta, fn, nc = d[:, 2], d[:, 3], d[:, 4]
    on = nc > 0.5
    imax = np.argmin(np.where(on, fn, 0.0))
    assert fn[imax] / -s["Fc"] == pytest.approx(1.0, rel=1e-4), (
        f"maximum tension: expected {-s['Fc']:.6e} N, got {fn[imax]:.6e} N")
    assert delta[imax] / s["deltac"] == pytest.approx(-0.48075, abs=2e-3), (
        f"overlap at maximum tension: expected -0.48075 deltac, got {delta[imax] / s['deltac']:.5f}")
    last = np.nonzero(on)[0][-1]
    gap_first_off = d[last + 1, 1]
    assert -delta[last] / s["deltac"] == pytest.approx(1.0, abs=1e-3), "last contact at -deltac"
    assert gap_first_off / s["deltac"] > 1.0, "broken only beyond -deltac"
    # F ~ sqrt(delta + deltac) near the double root: the last sample (1e-4 deltac before the
    # break) sits ~1 % above -5/9 Fc
    assert fn[last] / s["Fc"] == pytest.approx(-5 / 9, rel=2e-2), "force at breaking = -5/9 Fc"
    # separation work from equilibrium to breaking, trapezoid over the sampled curve
    work = np.trapezoid(fn[: last + 1], delta[: last + 1])  # integral of F d(delta), delta0 -> -deltac
    ratio = work / (s["Fc"] * s["deltac"])
    assert ratio == pytest.approx(1.5426, rel=0.01), f"separation work: expected 1.5426 Fc deltac, got {ratio:.4f}"


def test_sticking_threshold_wall_default_calibration():
    v = scenes.sticking_threshold(scenes.wall_impact, lo=0.1, hi=5.0, rtol=1e-3)
    assert v == pytest.approx(1.2, abs=0.05), f"0.6 um silica on a silica wall: threshold {v:.4f} m/s"


def test_sticking_without_asperity_is_about_a_tenth():
    v = scenes.sticking_threshold(scenes.wall_impact, lo=0.01, hi=5.0, rtol=1e-2, asperity="off")
    assert 0.05 < v < 0.3, f"threshold without asperity loss: {v:.4f} m/s (contact-model.md: ~0.1 x)"


def test_damping_does_not_change_the_threshold():
    on = scenes.sticking_threshold(scenes.wall_impact, lo=0.1, hi=5.0, rtol=1e-3)
    off = scenes.sticking_threshold(scenes.wall_impact, lo=0.1, hi=5.0, rtol=1e-3, damping="off")
    assert abs(on - off) / on < 0.02, f"threshold with damping {on:.4f}, without {off:.4f} m/s"


def test_bouncing_keeps_tangential_free_and_loses_energy():
    imp = scenes.wall_impact(3.0)
    assert not imp.stuck
    assert 0.0 < imp.restitution < 1.0


def test_oscillation_frequency_and_energy(tmp_path):
    out = tmp_path / "osc.dat"
    run_deck("pair_oscillation.in", {"out": out, "ndt": 200, "nperiods": 10}).close()
    d = np.loadtxt(out)
    s = scales()
    t, delta, ke, pe = d[:, 1], d[:, 2], d[:, 3], d[:, 4]
    x = delta - s["delta0"]
    up = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    tc = t[up] - x[up] * (t[up + 1] - t[up]) / (x[up + 1] - x[up])
    period = np.mean(np.diff(tc))
    assert period / s["T"] == pytest.approx(1.0, rel=2e-3), (
        f"period: expected 2 pi sqrt(m_mu/k_n) = {s['T']:.6e} s, got {period:.6e} s")
    etot = ke + pe
    amp = ke.max()
    assert np.ptp(etot) / amp < 1e-3, f"energy drift with damping off: {np.ptp(etot) / amp:.2e} of the vibration energy"


def test_default_damping_removes_95_percent_in_100_periods(tmp_path):
    out = tmp_path / "osc.dat"
    run_deck("pair_oscillation.in", {"out": out, "ndt": 50, "nperiods": 100, "damping": "default"}).close()
    d = np.loadtxt(out)
    ke, pe, dis = d[:, 3], d[:, 4], d[:, 5]
    e_vib = ke + pe - pe.min()  # vibration energy above the minimum of U
    e0 = e_vib[: 100].max()
    e100 = e_vib[-100:].max()
    assert e100 / e0 == pytest.approx(0.05, rel=0.1), f"vibration energy left after 100 T: {e100 / e0:.4f}"
    # the damping channel accounts for what was lost
    lost = (ke[0] + pe[0]) - (ke[-1] + pe[-1])
    assert dis[-1] == pytest.approx(lost, rel=2e-2), f"damping channel {dis[-1]:.4e} J vs energy lost {lost:.4e} J"


def test_energy_budget_closes_in_a_bounce():
    # v above the threshold; ndt such that v dt < deltac (the contact forms close to delta = 0,
    # so the snap-in remainder booked in the break channel is small and positive)
    inst = run_deck("pair_sticking.in", {"v": 1.5, "ndt": 200, "nperiods": 0.005})  # one step
    try:
        inst.command("compute kin all ke")
        inst.command("variable etot equal c_kin+pe+c_e[5]+c_e[6]+c_e[7]")
        inst.command("run 0 post no")
        e0 = inst.extract_variable("etot")
        inst.command("run 4000")
        e1 = inst.extract_variable("etot")
        de = [inst.extract_compute("e", 0, 1)[k] for k in (4, 5, 6)]
    finally:
        inst.close()
    assert de[0] > 0 and de[1] > 0 and de[2] > 0, f"break, asperity, damping channels: {de}"
    assert e1 == pytest.approx(e0, rel=1e-3), f"kinetic + elastic + dissipated: {e0:.6e} -> {e1:.6e} J"


def test_contacts_present_at_setup_are_initial_state():
    """Grains that touch when a run is set up (here: a pair and a grain on a wall, overlapping
    by delta0 and approaching at 0.5 m/s) start as contacts with U(delta0) as elastic energy:
    no snap-in or asperity heat, no asperity kick; the budget is conserved from there."""
    from dustagg.plugin import new_lammps

    r, v = 0.6e-6, 0.5
    sp, sw = scales(), scales(pair=False)
    L = 20 * r
    lmp = new_lammps()
    try:
        for c in ["units si", "atom_style sphere", "atom_modify map array", "boundary f f f",
                  "comm_modify vel yes", f"region box block {-L} {L} {-L} {L} {-L} {L}",
                  "create_box 1 box",
                  f"create_atoms 1 single {-r + sp['delta0'] / 2!r} 0 {5 * r}",
                  f"create_atoms 1 single {r - sp['delta0'] / 2!r} 0 {5 * r}",
                  f"create_atoms 1 single 0 0 {r - sw['delta0']!r}",
                  f"set type 1 diameter {2 * r}", "set type 1 density 2650",
                  f"velocity all set 0 0 {-v}", f"set atom 1 vx {v}", f"set atom 2 vx {-v}",
                  "set atom 1 vz 0", "set atom 2 vz 0",
                  "pair_style jkr/dt", "pair_coeff * * 0.025 5.4e10 0.17",
                  "fix wall all wall/jkr/dt plane z 0.0 lo", "fix nve all nve/sphere",
                  f"timestep {sp['T'] / 50!r}", "compute e all jkr/dt/energy",
                  "compute ke all ke", "thermo_style custom step pe c_ke c_e[5] c_e[6]",
                  "run 0 post no"]:
            lmp.command(c)
        ev = lmp.numpy.extract_compute("e", 0, 1).copy()
        vel = lmp.numpy.extract_atom("v").copy()
        ke0 = lmp.extract_compute("ke", 0, 0)
        # U(delta0) = -0.607 Fc deltac per contact (contact-model.md, Energy)
        u_pair, u_wall = -0.6071 * sp["Fc"] * sp["deltac"], -0.6071 * sw["Fc"] * sw["deltac"]
        assert ev[0] == pytest.approx(u_pair + u_wall, rel=2e-3), "elastic energy of the two contacts"
        assert np.all(ev[4:10] == 0.0), f"channels booked at setup: {ev[4:10]}"
        assert np.allclose(np.abs(vel[:, 0][:2]), v) and vel[2, 2] == -v, "a kick at setup"
        lmp.command("run 2000 post no")
        ev1 = lmp.numpy.extract_compute("e", 0, 1)
        e1 = lmp.extract_compute("ke", 0, 0) + ev1[0] + ev1[4:10].sum()
        assert e1 == pytest.approx(ke0 + ev[0], rel=2e-3), "budget from the initial state"
        assert ev1[6] > 0.0 and ev1[5] == 0.0, "damping dissipates; no asperity loss ever booked"
    finally:
        lmp.close()
