"""Speed of the tangential degrees of freedom (issue 3): pair jkr/dt + fix rolling/dt against
LAMMPS' pair_style granular with jkr + mindlin + rolling sds + twisting sds, set to the
closest equivalent parameters.

Two 1000-grain BPCA aggregates (dustagg builders, seeds 11 and 12) collide head-on at 1 m/s,
placed just out of contact by dustagg.campaign.placement.collision_setup (the data file of
benchmarks/bench_pair.py). Every variant runs on the same data file, with the same timestep
(dt = fix rolling/dt's recommended dt with all dofs, 1/50 of the sliding period: the step
inputs/aggregate_collision.in takes with friction on) and the same number of steps, in this
one process, interleaved (variant A, B, C, ..., A, B, C, ...); the median of the repeats is
reported as atom-steps per second.

Variants, each dof switched on alone and then all together:

  ours (inputs/aggregate_collision.in)         granular (benchmarks/granular_baseline.in)
  normal      friction off                     tangential linear_nohistory 0 0
  +slide      rolling/dt roll off twist off    tangential mindlin NULL 0 mu_s
  +roll       rolling/dt slide off twist off   linear_nohistory 0 0 + rolling sds k_roll 0 mu_roll
  +twist      rolling/dt roll off slide off    linear_nohistory 0 0 + twisting sds k_tw 0 mu_tw
  all         rolling/dt                       mindlin + rolling sds + twisting sds

Parameter mapping (doc 4 = shared/docs/contact-model.md section 4; like grains, R = r/2;
LAMMPS' JKR Coulomb limits use F_ncrit = |F_ne + 2 F_pulloff|, F_pulloff = 3 pi gamma R = Fc,
which is 2 Fc at the equilibrium contact where the elastic JKR force F_ne is 0):

  sliding   k_s = 8 G* a0 (1/G* = sum (2 - nu)/G)  <->  mindlin k_t = 8 G_eff a, the same G_eff
            mixing: equal at a = a0 (NULL: LAMMPS scales it with the current a; ours is fixed
            unless scale_with_a yes). Critical force k_s zeta_crit  <->  mu_s F_ncrit:
            mu_s = k_s zeta_crit / (2 Fc).
  rolling   k_r = 4 Fc/R  <->  k_roll (LAMMPS: F_roll = -k_roll xi, torque R_eff n x F_roll,
            xi integrated from R_eff (w_i - w_j) x n: the same torque per displacement as
            M = k_r R n x xi). Critical torque k_r xi_crit R  <->  mu_roll F_ncrit R_eff:
            mu_roll = k_r xi_crit / (2 Fc) = 2 xi_crit / R.
  twisting  k_t = (16/3) G_red a0^3  <->  k_twist; critical torque k_t phi_crit  <->
            mu_twist F_ncrit: mu_twist = k_t phi_crit / (2 Fc) (a length).
  damping   none on the tangential dofs in either (x_gamma_t = gamma_roll = gamma_twist = 0).

What cannot be matched: LAMMPS' limits are Coulomb-type, proportional to |F_ne + 2 Fc|, which
varies with the load of each contact (0 at F_ne = -2 Fc, larger in compression), while doc 4's
are displacement limits fixed by the material (zeta_crit, xi_crit, phi_crit independent of the
load); the equality holds only at the equilibrium contact. LAMMPS' springs integrate the
relative surface velocity (history vectors projected back onto the tangent plane each step),
ours are exact geometric displacements of the contact pointers (rotated with Rodrigues'
formula), so large rotations of a contact differ; LAMMPS' mindlin also scales k with a.

    .venv/bin/python benchmarks/bench_friction.py [--repeats 5] [--steps 1000]
"""

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_pair import collision_data, timed_run  # noqa: E402  (same placement, data file, timing)
from dustagg import scenes  # noqa: E402
from dustagg.decks import deck_path  # noqa: E402
from dustagg.materials import contact_scales  # noqa: E402

# silica, the defaults of both decks
RADIUS, DENSITY, GAMMA, E, NU, NDT = 0.6e-6, 2650.0, 0.025, 5.4e10, 0.17, 50
XI_CRIT = 2e-9


def mapping(r=RADIUS, gamma=GAMMA, E=E, nu=NU):
    """Doc 4 springs and critical values of like grains and the granular parameters that match
    them at the equilibrium contact (module docstring)."""
    c = contact_scales(r, DENSITY, gamma, E / (2 * (1 - nu**2)), nu)
    ks, zc, kr, xc, kt, pc = c["ks"], c["zeta_crit"], c["kr"], XI_CRIT, c["kt"], c["phi_crit"]
    fncrit = 2 * c["Fc"]
    return dict(R=c["R"], a0=c["a0"], Fc=c["Fc"], T=c["T"], ks=ks, zeta_crit=zc, kr=kr,
                xi_crit=xc, kt=kt, phi_crit=pc, mu_s=ks * zc / fncrit, k_roll=kr,
                mu_roll=kr * xc / fncrit, k_twist=kt, mu_twist=kt * pc / fncrit)


def friction_ndt(m):
    """The deck's steps per normal period that give fix rolling/dt's recommended dt (every
    variant runs at it): period/ndt just below that dt."""
    return m["T"] / scenes.recommended_dt(radius=RADIUS, density=DENSITY) * (1 + 1e-9)


def variants(m):
    nohist = "linear_nohistory 0.0 0.0"
    mindlin = f"mindlin NULL 0.0 {m['mu_s']:.10g}"
    roll = f"rolling sds {m['k_roll']:.10g} 0.0 {m['mu_roll']:.10g}"
    twist = f"twisting sds {m['k_twist']:.10g} 0.0 {m['mu_twist']:.10g}"
    # name: (fix rolling/dt options or None for no fix, granular tangential, rolling, twisting)
    return {
        "normal": (None, nohist, "", ""),
        "+slide": ("roll off twist off", mindlin, "", ""),
        "+roll": ("slide off twist off", nohist, roll, ""),
        "+twist": ("roll off slide off", nohist, "", twist),
        "all": ("", mindlin, roll, twist),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--only", default=None, help="comma-separated variant names (default: all)")
    args = ap.parse_args()

    m = mapping()
    ndt = friction_ndt(m)
    var = variants(m)
    names = args.only.split(",") if args.only else list(var)

    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "two_bpca.data"
        n = collision_data(data)
        ours = {k: [] for k in names}
        base = {k: [] for k in names}
        counts, dts = {}, set()
        common = {"data": data, "ndt": repr(ndt)}
        for _ in range(args.repeats):
            for name in names:
                opts, tang, roll, twist = var[name]
                v = dict(common, final=Path(tmp) / "f.dump", restart_out=Path(tmp) / "f.restart",
                         energies=Path(tmp) / "e.txt", friction="off" if opts is None else "on")
                if opts:
                    v["friction_options"] = opts
                t, nc_o, dt_o = timed_run(deck_path("aggregate_collision.in"), v, args.steps)
                ours[name].append(t)
                t, nc_g, dt_g = timed_run(HERE / "granular_baseline.in",
                                          dict(common, tangential=tang, rolling=roll, twisting=twist),
                                          args.steps)
                base[name].append(t)
                counts[name] = (nc_o, nc_g)
                dts.update((dt_o, dt_g))

    print(f"friction speed: {n} atoms (two 1000-grain BPCA, head-on 1 m/s), {args.steps} steps, "
          f"median of {args.repeats}, interleaved")
    print(f"  dt = {min(dts):.6g} s for every run (spread {max(dts) / min(dts) - 1:.1e}; "
          f"fix rolling/dt recommended dt, ndt = {ndt:.4f} per normal period)")
    print("  granular parameters (equal to doc 4 at the equilibrium contact, F_ncrit = 2 Fc = "
          f"{2 * m['Fc']:.5g} N):")
    print(f"    mindlin k = 8 G_eff a (NULL; = k_s = {m['ks']:.5g} N/m at a0 = {m['a0']:.5g} m), "
          f"mu_s = k_s zeta_crit/(2 Fc) = {m['mu_s']:.5g}")
    print(f"    rolling sds k_roll = 4 Fc/R = {m['k_roll']:.5g} N/m, "
          f"mu_roll = 2 xi_crit/R = {m['mu_roll']:.5g}")
    print(f"    twisting sds k_twist = (16/3) G_red a0^3 = {m['k_twist']:.5g} N m, "
          f"mu_twist = k_t phi_crit/(2 Fc) = {m['mu_twist']:.5g} m")
    print(f"\n  {'dofs':<8}{'jkr/dt+rolling/dt':>20}{'granular':>14}{'ratio':>8}"
          f"{'cost/normal ours':>18}{'granular':>10}{'overlaps ours/gran':>21}")
    print(f"  {'':<8}{'[atom-steps/s]':>20}{'[atom-steps/s]':>14}{'':>8}")
    mo = {k: statistics.median(v) for k, v in ours.items()}
    mb = {k: statistics.median(v) for k, v in base.items()}
    for name in names:
        cost_o = mo[name] / mo["normal"] if "normal" in mo else float("nan")
        cost_b = mb[name] / mb["normal"] if "normal" in mb else float("nan")
        print(f"  {name:<8}{n * args.steps / mo[name]:20.4g}{n * args.steps / mb[name]:14.4g}"
              f"{mb[name] / mo[name]:8.2f}{cost_o:18.2f}{cost_b:10.2f}"
              f"{counts[name][0]:>12.0f}/{counts[name][1]:<8.0f}")
    print("  ratio = granular time / jkr/dt time (> 1: jkr/dt faster); cost = time / time of the "
          "normal-only run of the same style")
    spread = {k: (max(v) - min(v)) / statistics.median(v) for k, v in list(ours.items()) + []}
    print("  spread (max-min)/median of the repeats, ours: "
          + ", ".join(f"{k} {s:.0%}" for k, s in spread.items()))


if __name__ == "__main__":
    main()
