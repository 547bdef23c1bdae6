"""M3: quasi-static compression of a dust cake, phi(P) (``dustagg material compress``).

Set-up (deck ``inputs/material_compress.in``): an RBD cake relaxed on a fixed adhesive floor
(``open``: ``build_rbd_cake``'s cylinder, sides free, as Blum & Schräpler 2004; ``periodic``:
a laterally periodic RBD deposit, the confined variant) and a flat wall moving down at the
constant speed V (default 0.05 m/s).

Measured: the moving wall's force every step (``force.dat``), reduced to blocks of K = 10
steps keeping the maximum (a new wall contact starts in tension and makes F jump); the curve
starts once the wall has >= 5 contacts. At every position frame: gap h, P_S0 = F/S0 and
P_S = F/S (S: union of the grains' disks projected on the wall plane; S0 at the start),
phi in the control cylinder coaxial with the cake of radius R_c = R_cake - r0 and height h
(exact sphere-slab x sphere-cylinder volume by Gauss-Legendre quadrature over z of the
circle-circle lens area), phi_err = |phi(R_c - r0) - phi(R_c)|, S/S0, mean coordination.
For ``periodic`` phi is the grain volume over L^2 h.

Resumable: the run folder holds ``state.json`` (the parameters), the relaxed cake, the
restart files and the force/frame files; running the same command again continues from the
newest restart file (force rows past it are dropped first).
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np

from ..aggregates.io import write_lammps_data
from ..atomic import atomic_write_json
from ..decks import lmp_process
from .common import (Mat, Output, check_choice, check_int, check_positive, jsonable, lab_data,
                     lmp_command)
from .packings import rbd_cake, rbd_periodic, settle_on_floor

GEOMETRIES = ("open", "periodic")
K_BLOCK = 10
MIN_WALL_CONTACTS = 5
_GL = np.polynomial.legendre.leggauss(48)


# ------------------------------------------------------------------------------ geometry
def lens_area(r: np.ndarray, d: np.ndarray, R: float) -> np.ndarray:
    """Area of the intersection of disks of radius ``r`` at distance ``d`` from the centre of
    a disk of radius ``R`` (vectorised)."""
    r = np.asarray(r, float)
    d = np.asarray(d, float)
    out = np.zeros(np.broadcast(r, d).shape)
    r, d = np.broadcast_to(r, out.shape), np.broadcast_to(d, out.shape)
    inside = d + r <= R
    out[inside] = np.pi * r[inside] ** 2
    cover = (d + R <= r) & ~inside
    out[cover] = np.pi * R * R
    part = (d < r + R) & ~inside & ~cover & (r > 0)
    rp, dp = r[part], d[part]
    c1 = np.clip((dp * dp + rp * rp - R * R) / (2 * dp * rp), -1, 1)
    c2 = np.clip((dp * dp + R * R - rp * rp) / (2 * dp * R), -1, 1)
    out[part] = (rp * rp * np.arccos(c1) + R * R * np.arccos(c2)
                 - 0.5 * np.sqrt(np.clip((-dp + rp + R) * (dp + rp - R) * (dp - rp + R)
                                         * (dp + rp + R), 0, None)))
    return out


def volume_in_cylinder(pos: np.ndarray, r0: float, Rc: float, z0: float, z1: float,
                       centre=(0.0, 0.0)) -> float:
    """Volume of spheres (radius r0, centres ``pos``) inside the cylinder of radius Rc about
    the z axis through ``centre`` between z0 and z1 (48-point Gauss-Legendre in z per sphere
    over its part of the slab; exact to < 1e-6 relative for a sphere fully inside)."""
    d = np.hypot(pos[:, 0] - centre[0], pos[:, 1] - centre[1])
    lo = np.maximum(pos[:, 2] - r0, z0)
    hi = np.minimum(pos[:, 2] + r0, z1)
    ok = (hi > lo) & (d < Rc + r0)
    if not ok.any():
        return 0.0
    x, w = _GL
    lo, hi, zc, dd = lo[ok], hi[ok], pos[ok, 2], d[ok]
    z = 0.5 * (hi - lo)[:, None] * x[None] + 0.5 * (hi + lo)[:, None]
    rz = np.sqrt(np.clip(r0 * r0 - (z - zc[:, None]) ** 2, 0, None))
    a = lens_area(rz, np.broadcast_to(dd[:, None], rz.shape), Rc)
    return float((0.5 * (hi - lo) * (a * w[None]).sum(axis=1)).sum())


def projected_area(pos: np.ndarray, r0: float, h: float | None = None) -> float:
    """Union of the grains' disks projected on the wall plane (lattice count, spacing r0/25)."""
    from ..aggregates.metrics import _union_area_lattice

    return _union_area_lattice(pos[:, :2], np.full(len(pos), r0), h or r0 / 25.0,
                               np.array([0.31, 0.17]) * (h or r0 / 25.0))


def coordination(pos: np.ndarray, r0: float, L: float | None = None, deltac: float = 0.0
                 ) -> float:
    """Mean number of contacts per grain: centre distances below 2 r0 + deltac (a contact
    lives until it is stretched past deltac)."""
    from scipy.spatial import cKDTree

    if L:
        p = pos.copy()
        p[:, :2] %= L
        top = p[:, 2].max() + 4 * r0
        tree = cKDTree(np.column_stack([p[:, :2], p[:, 2] - p[:, 2].min()]),
                       boxsize=[L, L, top + 10 * r0])
    else:
        tree = cKDTree(pos)
    return 2.0 * len(tree.query_pairs(2 * r0 + deltac)) / len(pos)


# ------------------------------------------------------------------------------ running
class CompressRun:
    """One compression run in ``folder`` (resumable). Parameters are checked in ``__init__``
    before anything runs."""

    def __init__(self, folder, mat: Mat, *, n: int = 300, geometry: str = "open",
                 V: float = 0.05, strain: float = 0.6, walls: str = "adhesive",
                 seed: int = 1, ndt: float = 50, friction: str = "on",
                 friction_options: str = "", np_ranks: int = 1, frames: int = 100,
                 restarts: int = 20, aspect: float = 1.0):
        where = "dustagg material compress"
        self.n = check_int(where, "--n", n, 20)
        check_choice(where, "--geometry", geometry, GEOMETRIES)
        self.V = check_positive(where, "--V", V)
        if not (0 < strain < 0.95):
            raise ValueError(f"{where}: --strain = {strain!r} must be in (0, 0.95): the wall "
                             "travels that fraction of the initial gap")
        check_choice(where, "--walls", walls, ("adhesive", "nonadhesive"))
        check_positive(where, "--ndt", ndt)
        check_choice(where, "--friction", friction, ("on", "off"))
        self.np = check_int(where, "--np", np_ranks, 1)
        check_int(where, "--frames", frames, 2)
        check_int(where, "--restarts", restarts, 1)
        check_positive(where, "--aspect", aspect)
        self.mat, self.geometry, self.strain, self.walls = mat, geometry, strain, walls
        self.seed, self.ndt, self.friction, self.fopts = seed, ndt, friction, friction_options
        self.frames, self.restarts, self.aspect = frames, restarts, aspect
        self.folder = Path(folder)
        self.params = {"material": mat.to_dict(), "n": self.n, "geometry": geometry, "V": V,
                       "strain": strain, "walls": walls, "seed": seed, "ndt": ndt,
                       "friction": friction, "friction_options": friction_options,
                       "frames": frames, "restarts": restarts, "aspect": aspect}

    # -- preparation
    def prepare(self) -> dict:
        """Build and relax the cake once (kept in the folder); returns the state."""
        self.folder.mkdir(parents=True, exist_ok=True)
        sfile = self.folder / "state.json"
        if sfile.is_file():
            st = json.loads(sfile.read_text())
            if st["params"] != jsonable(self.params):
                raise ValueError(f"dustagg material compress: {self.folder} holds a run with "
                                 f"other parameters ({st['params']}); use another --out")
            return st
        m = self.mat
        if self.geometry == "open":
            pos, nf, Rc, phi_b = rbd_cake(self.n, m, self.seed, self.aspect)
            L = None
        else:
            # side chosen so that n grains at phi ~ 0.15 make a cake of height ~ aspect*L
            L = (self.n * m.mass / m.rho / (0.15 * self.aspect)) ** (1 / 3)
            pos = rbd_periodic(self.n, m.r0, L, self.seed)
            Rc, phi_b = None, None
        pos, info = settle_on_floor(self.folder / "settle", pos, m, periodic_L=L,
                                    friction=self.friction)
        if self.walls == "nonadhesive":
            # relaxed on an adhesive floor the bottom grains overlap it by the adhesive wall's
            # delta0, a hundred times the non-adhesive one: lift the cake so that the lowest
            # grain just touches the floor
            pos[:, 2] += m.r0 - pos[:, 2].min()
        H = float(pos[:, 2].max() + m.r0)
        if H < 2 * m.r0 * 1.5:
            raise ValueError(f"dustagg material compress: the cake ({H:.3g} m high) is "
                             "thinner than about one grain; use more grains (--n)")
        h0 = H + 0.05 * m.r0  # the top wall just above the highest grain
        if self.geometry == "open":
            box = np.array([[pos[:, 0].min() - 4 * m.r0, pos[:, 0].max() + 4 * m.r0],
                            [pos[:, 1].min() - 4 * m.r0, pos[:, 1].max() + 4 * m.r0],
                            [-2 * m.r0, h0 + 2 * m.r0]])
        else:
            box = np.array([[0, L], [0, L], [-2 * m.r0, h0 + 2 * m.r0]])
        write_lammps_data(self.folder / "cake.data", (pos, np.full(len(pos), m.r0)),
                          density=m.rho, box=box, title="dustagg material compress cake")
        s = m.scales()
        dt_guess = s["T"] / self.ndt  # refined from the deck's printed dt at the first run
        travel = self.strain * h0
        st = {"params": jsonable(self.params), "h0": h0, "H": H, "L": L,
              "R_cake": Rc if Rc else None, "phi_builder": phi_b, "settle": info,
              "centre": [float(pos[:, 0].mean()), float(pos[:, 1].mean())] if Rc else None,
              "S0": float(L * L) if L else projected_area(pos, m.r0),
              "travel": travel, "t_end": travel / self.V, "dt": None, "dt_guess": dt_guess}
        atomic_write_json(sfile, st)
        return st

    def _dt(self, st) -> float:
        """The deck's timestep (a run 0 of the deck, recorded in state.json)."""
        if st.get("dt"):
            return st["dt"]
        from ..decks import run_deck

        (self.folder / "probe").mkdir(exist_ok=True)
        lmp = run_deck("material_compress.in", {**self._vars(st, 1), "nsteps": 1,
                                                 "force": str(self.folder / "probe.dat"),
                                                 "rdir": str(self.folder / "probe"),
                                                 "dump_prefix": str(self.folder / "probe" / "f"),
                                                 "every_restart": 10, "every_dump": 10})
        dt = float(lmp.extract_global("dt"))
        lmp.close()
        for f in (self.folder / "probe").glob("*"):
            f.unlink()
        (self.folder / "probe").rmdir()
        (self.folder / "probe.dat").unlink(missing_ok=True)
        st["dt"] = dt
        atomic_write_json(self.folder / "state.json", st)
        return dt

    def _vars(self, st, nsteps) -> dict:
        return {**self.mat.deck_vars(), "data": str(self.folder / "cake.data"),
                "geometry": self.geometry, "h0": repr(st["h0"]), "V": repr(self.V),
                "walls": self.walls, "ndt": self.ndt, "friction": self.friction,
                "friction_options": self.fopts, "nsteps": nsteps,
                "force": str(self.folder / "force.dat"),
                "every_dump": max(1, nsteps // self.frames),
                "dump_prefix": str(self.folder / "frames" / "frame"),
                "rdir": str(self.folder / "restart"),
                "every_restart": max(1, nsteps // self.restarts)}

    def latest_restart(self) -> tuple[Path | None, int]:
        best, step = None, -1
        for f in (self.folder / "restart").glob("cake.*.restart"):
            k = int(f.name.split(".")[1])
            if k > step:
                best, step = f, k
        return best, step

    def run(self, progress: bool = True, kill_at_step: int | None = None) -> dict:
        """Run or resume to the end; returns the state. ``kill_at_step`` (for tests of
        resumption): SIGKILL the LAMMPS process once it has passed that step and written a
        restart file beyond its start, and return."""
        from tqdm import tqdm

        st = self.prepare()
        dt = self._dt(st)
        nsteps = int(math.ceil(st["t_end"] / dt))
        (self.folder / "frames").mkdir(exist_ok=True)
        (self.folder / "restart").mkdir(exist_ok=True)
        rfile, rstep = self.latest_restart()
        if rstep >= nsteps:
            return st
        var = self._vars(st, nsteps)
        force = self.folder / "force.dat"
        if rfile is not None:
            var.update({"start": "restart", "restart": str(rfile)})
            _truncate_force(force, rstep)
        else:
            force.unlink(missing_ok=True)
        cmd = lmp_command("material_compress.in", var, self.np,
                          log=str(self.folder / f"log.{max(rstep, 0)}.lammps"))
        proc = lmp_process(cmd, wait=False, stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, text=True, start_new_session=True)
        bar = tqdm(total=nsteps, initial=max(rstep, 0), desc=f"compress N={self.n}",
                   unit="step", disable=not progress)
        done = max(rstep, 0)
        try:
            while proc.poll() is None:
                time.sleep(0.05 if kill_at_step is not None else 1.0)
                last = _last_force_row(force)
                if last is not None:
                    step = int(last[0])
                    bar.update(max(0, step - done))
                    done = max(done, step)
                    phi = self.current_phi(st)
                    bar.set_postfix(t=f"{step * dt:.3g}s", h=f"{last[1]:.3g}m",
                                    F=f"{last[2]:.3g}N", phi=f"{phi:.3f}" if phi else "-")
                self._prune_restarts()
                if (kill_at_step is not None and done >= kill_at_step
                        and self.latest_restart()[1] > rstep):
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
                    return st
        finally:
            bar.close()
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        if proc.returncode != 0:
            raise RuntimeError(f"dustagg material compress: LAMMPS failed (rc {proc.returncode})"
                               f": {' '.join(cmd)}\n{proc.stderr.read()[-2000:]}")
        self._prune_restarts(keep=1)
        return st

    def _prune_restarts(self, keep: int = 2):
        files = sorted((self.folder / "restart").glob("cake.*.restart"),
                       key=lambda f: int(f.name.split(".")[1]))
        for f in files[:-keep]:
            f.unlink(missing_ok=True)

    def current_phi(self, st) -> float | None:
        fr = sorted((self.folder / "frames").glob("frame.*.txt"),
                    key=lambda f: int(f.name.split(".")[1]))
        if len(fr) < 1:
            return None
        try:
            step, pos = read_frame(fr[-1])
        except (ValueError, IndexError):
            return None
        force = _last_force_row(self.folder / "force.dat")
        h = st["h0"] - self.V * step * st["dt"] if force is None else force[1]
        return self.phi(st, pos, h)[0]

    # -- analysis
    def phi(self, st, pos, h) -> tuple[float, float]:
        m = self.mat
        vg = 4.0 / 3.0 * math.pi * m.r0 ** 3
        if self.geometry == "periodic":
            inside = ((pos[:, 2] > -m.r0) & (pos[:, 2] < h + m.r0)).sum()
            return float(inside * vg / (st["L"] ** 2 * h)), 0.0
        Rc = st["R_cake"] - m.r0
        c = st["centre"]
        v1 = volume_in_cylinder(pos, m.r0, Rc, 0.0, h, c)
        v2 = volume_in_cylinder(pos, m.r0, Rc - m.r0, 0.0, h, c)
        p1 = v1 / (math.pi * Rc * Rc * h)
        p2 = v2 / (math.pi * (Rc - m.r0) ** 2 * h)
        return p1, abs(p2 - p1)

    def analyse(self) -> dict:
        """compression.csv rows (one per frame) and force_blocks (block maxima)."""
        st = json.loads((self.folder / "state.json").read_text())
        dt = st["dt"]
        f = np.loadtxt(self.folder / "force.dat", ndmin=2)
        # duplicates (a resumed run re-prints its first step): keep the last of each step
        _, idx = np.unique(f[::-1, 0], return_index=True)
        f = f[::-1][idx]
        nb = len(f) // K_BLOCK
        blk = f[:nb * K_BLOCK].reshape(nb, K_BLOCK, 4)
        bmax = blk[:, :, 2].max(axis=1)
        blocks = [{"t": float(blk[i, -1, 0] * dt), "step": int(blk[i, -1, 0]),
                   "h": float(blk[i, -1, 1]), "F_raw": float(blk[i, -1, 2]),
                   "F_blockmax": float(bmax[i]), "n_wall_contacts": int(blk[i, -1, 3])}
                  for i in range(nb)]
        bsteps = blk[:, -1, 0] if nb else np.array([])
        rows = []
        S0 = st["S0"]
        started = False
        prev_step = -1
        for fr in sorted((self.folder / "frames").glob("frame.*.txt"),
                         key=lambda p: int(p.name.split(".")[1])):
            step, pos = read_frame(fr)
            j = np.searchsorted(f[:, 0], step)
            if j >= len(f):
                continue
            h, Fraw, nw = f[j, 1], f[j, 2], int(f[j, 3])
            # the block maxima of the stretch since the previous frame, averaged: one point
            # of the curve per frame (the single blocks scatter with every contact event)
            sel = (bsteps > prev_step) & (bsteps <= step) if nb else np.zeros(0, bool)
            Fb = float(bmax[sel].mean()) if sel.any() else Fraw
            prev_step = step
            started = started or nw >= MIN_WALL_CONTACTS
            S = st["S0"] if self.geometry == "periodic" else projected_area(pos, self.mat.r0)
            phi, err = self.phi(st, pos, h)
            rows.append({"t": step * dt, "step": step, "h": h, "F_raw": Fraw, "F_blockmax": Fb,
                         "n_wall_contacts": nw, "P_S0": Fb / S0, "P_S": Fb / S,
                         "phi": phi, "phi_err": err, "S_over_S0": S / S0,
                         "coordination": coordination(pos, self.mat.r0, st["L"],
                                                      self.mat.scales()["deltac"]),
                         "on_curve": int(started)})
        runmax = -np.inf
        for r in rows:
            runmax = max(runmax, r["P_S0"]) if r["on_curve"] else runmax
            r["P_S0_runmax"] = runmax if r["on_curve"] else float("nan")
        return {"state": st, "rows": rows, "blocks": blocks}


def read_frame(path) -> tuple[int, np.ndarray]:
    with open(path) as f:
        lines = f.read().split("\n")
    step = int(lines[1])
    n = int(lines[3])
    a = np.array(" ".join(lines[9:9 + n]).split(), dtype=float).reshape(n, 4)
    return step, a[np.argsort(a[:, 0]), 1:4]


def _last_force_row(path):
    try:
        with open(path, "rb") as f:
            f.seek(0, 2)
            size = f.tell()
            f.seek(max(0, size - 400))
            tail = f.read().decode(errors="ignore").strip().split("\n")
        for line in reversed(tail):
            p = line.split()
            if len(p) == 4:
                return [float(x) for x in p]
    except (OSError, ValueError):
        return None
    return None


def _truncate_force(path: Path, step: int) -> None:
    if not path.is_file():
        return
    keep = [l for l in path.read_text().splitlines()
            if l.strip() and len(l.split()) == 4 and int(float(l.split()[0])) < step]
    path.write_text("\n".join(keep) + ("\n" if keep else ""))


# ------------------------------------------------------------------------------ the study
def summarise(rows: list[dict], phi0: float | None = None) -> dict:
    """Onset pressure (the largest P_S0 reached, P_S0_runmax, when phi first exceeds its
    initial value by 0.01 on the curve), saturation phi (the largest phi reached), final S/S0,
    max pressure."""
    cur = [r for r in rows if r["on_curve"]]
    if not rows:
        return {}
    p0 = rows[0]["phi"] if phi0 is None else phi0
    onset = next((r["P_S0_runmax"] for r in cur if r["phi"] > p0 + 0.01
                  and r["P_S0_runmax"] > 0), None)
    return {"phi_initial": p0, "onset_P_S0": onset,
            "phi_max": max(r["phi"] for r in rows), "S_over_S0_final": rows[-1]["S_over_S0"],
            "P_S0_max": max((r["P_S0"] for r in cur), default=None),
            "h_final": rows[-1]["h"], "n_frames": len(rows)}


def run(out_folder, mat: Mat, *, sizes=(300,), speeds=(0.05,), geometries=("open",),
        walls=("adhesive",), friction_options=("",), strain: float = 0.6, seed: int = 1,
        ndt: float = 50, np_ranks: int = 1, frames: int = 100, task_index: int = 0,
        task_count: int = 1, progress: bool = True) -> dict:
    """The M3 sweep (every combination of sizes, speeds, geometries, walls, friction
    options), each in its own resumable sub-folder; ``task_index``/``task_count`` pick a share
    (SLURM arrays). Writes compression_<run>.csv per run, compression.png, meta.json."""
    where = "dustagg material compress"
    if not sizes or not speeds:
        raise ValueError(f"{where}: --sizes and --V need at least one value")
    runs = []
    for n in sizes:
        for V in speeds:
            for g in geometries:
                for w in walls:
                    for fo in friction_options:
                        tag = (f"N{n}_V{V:g}_{g}_{w}" + (f"_{fo.replace(' ', '-')}" if fo else ""))
                        runs.append((tag, CompressRun(Path(out_folder) / "runs" / tag, mat, n=n,
                                                      geometry=g, V=V, strain=strain, walls=w,
                                                      seed=seed, ndt=ndt, friction="on",
                                                      friction_options=fo, np_ranks=np_ranks,
                                                      frames=frames)))
    share = runs[task_index::task_count]
    out = Output(out_folder, "M3 compress", {"material": mat.to_dict(), "sizes": list(sizes),
                                             "speeds": list(speeds), "geometries": list(geometries),
                                             "walls": list(walls),
                                             "friction_options": list(friction_options),
                                             "strain": strain, "seed": seed, "ndt": ndt,
                                             "np": np_ranks, "frames": frames,
                                             "task": [task_index, task_count]})
    for tag, r in share:
        r.run(progress=progress)
    results, curves = {}, {}
    for tag, r in runs:  # everything finished so far (all tasks of an array)
        rf, step = r.latest_restart()
        if not (r.folder / "force.dat").is_file():
            continue
        a = r.analyse()
        out.write_csv(f"compression_{tag}.csv", a["rows"], f"M3 {tag}: F_blockmax = mean "
                      f"over the stretch since the previous frame of the maxima of F in blocks "
                      f"of {K_BLOCK} steps; P_S0 = F_blockmax/S0, P_S = F_blockmax/S, "
                      f"P_S0_runmax its largest value so far; on_curve once the wall has >= "
                      f"{MIN_WALL_CONTACTS} contacts")
        out.write_csv(f"force_blocks_{tag}.csv", a["blocks"], f"M3 {tag}: moving-wall force, "
                      f"raw (last step of the block) and maximum of each block of {K_BLOCK} steps")
        results[tag] = {**summarise(a["rows"]), "complete": bool(
                            step >= 0 and a["rows"]
                            and a["rows"][-1]["h"] <= a["state"]["h0"] * (1 - r.strain) * 1.01),
                        "settle": a["state"]["settle"], "N": r.n, "V": r.V,
                        "geometry": r.geometry, "walls": r.walls}
        curves[tag] = a["rows"]
        if r.geometry == "open":
            snapshots(out.path(f"snapshots_{tag}.png"), r.folder, a["rows"], mat.r0)
    plot(out.path("compression.png"), curves, mat)
    out.write_meta(results)
    return results


def guttler_fit(P, phi1=0.15, phi2=0.58, delta=0.58, Pm=1.3e4):
    """Güttler et al. 2009 omnidirectional fit phi2 - (phi2-phi1)/(exp((lg P - lg Pm)/D)+1)."""
    return phi2 - (phi2 - phi1) / (np.exp((np.log10(P) - np.log10(Pm)) / delta) + 1)


SNAPSHOT_P = (2e2, 2e3, 5e3, 1e4)


def snapshots(path, folder, rows, r0):
    """Side views (x-z) of the frames at which the largest pressure first reaches 2e2, 2e3,
    5e3 and 1e4 Pa (those reached)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection

    picks = []
    for P in SNAPSHOT_P:
        r = next((x for x in rows if x["on_curve"] and x["P_S0_runmax"] >= P), None)
        if r is not None:
            picks.append((P, r))
    if not picks:
        return None
    fig, axs = plt.subplots(1, len(picks), figsize=(3.2 * len(picks), 3.4), squeeze=False)
    for ax, (P, r) in zip(axs[0], picks):
        _, pos = read_frame(Path(folder) / "frames" / f"frame.{int(r['step'])}.txt")
        d = np.full(len(pos), 2 * r0 * 1e6)
        ax.add_collection(EllipseCollection(d, d, 0, units="x", offsets=pos[:, [0, 2]] * 1e6,
                                            offset_transform=ax.transData, facecolor="tan",
                                            edgecolor="k", linewidth=0.2))
        ax.axhline(0, color="k")
        ax.axhline(r["h"] * 1e6, color="k")
        ax.set_xlim(pos[:, 0].min() * 1e6 - 1, pos[:, 0].max() * 1e6 + 1)
        ax.set_ylim(-1, max(x["h"] for x in rows) * 1e6 + 1)
        ax.set_aspect("equal")
        ax.set_title(f"P >= {P:g} Pa: phi {r['phi']:.2f}", fontsize=8)
        ax.set_xlabel("x [µm]")
    axs[0][0].set_ylabel("z [µm]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def kataoka(phi, mat):
    """Kataoka et al. 2013 (form to verify): P = (E_roll/r0^3) phi^3, E_roll = 6 pi^2 gamma R
    xi_crit with R = r0/2, xi_crit = 2 nm."""
    e_roll = 6 * math.pi ** 2 * mat.gamma * mat.r0 / 2 * 2e-9
    return e_roll / mat.r0 ** 3 * phi ** 3


def tatsuuma(phi, mat, phi_max=0.74):
    """Tatsuuma et al. 2023 (form to verify): P = (E_roll/r0^3)(1/phi - 1/phi_max)^(-3)."""
    e_roll = 6 * math.pi ** 2 * mat.gamma * mat.r0 / 2 * 2e-9
    return e_roll / mat.r0 ** 3 * (1 / phi - 1 / phi_max) ** -3


def plot(path, curves, mat=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lab, _ = lab_data("blum_compression")
    ref = {r["quantity"]: r for r in lab}
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.5))
    for tag, rows in curves.items():
        c = [r for r in rows if r["on_curve"] and r["P_S0_runmax"] > 0]
        if c:
            P = np.array([r["P_S0_runmax"] for r in c])
            ax.errorbar(P, [r["phi"] for r in c], yerr=[r["phi_err"] for r in c], fmt=".-",
                        ms=3, lw=0.7, label=tag)
            bx.semilogx(P, [r["S_over_S0"] for r in c], ".-", ms=3, label=tag)
    P = np.logspace(1, 6, 100)
    ax.semilogx(P, guttler_fit(P, ref["phi0"]["value"], ref["guttler_phi2"]["value"],
                                ref["guttler_delta"]["value"], ref["guttler_Pm"]["value"]),
                "k--", lw=1, label="Güttler 2009 omnidirectional fit (unverified)")
    p0 = ref["phi0"]
    ax.axhspan(p0["value"] - p0["sigma"], p0["value"] + p0["sigma"], color="grey", alpha=0.3,
               label="Blum & Schräpler 2004: phi0 = 0.15 ± 0.01")
    ax.axhline(ref["phi_saturation"]["value"], color="k", lw=0.8,
               label="unidirectional saturation 0.33")
    ax.axvspan(ref["onset_P_lo"]["value"], ref["onset_P_hi"]["value"], color="orange",
               alpha=0.15, label="onset range (unverified)")
    if mat is not None and any("periodic" in t for t in curves):
        ph = np.linspace(0.1, 0.5, 50)
        ax.semilogx(kataoka(ph, mat), ph, "m:", lw=1, label="Kataoka 2013 form (periodic)")
        ax.semilogx(tatsuuma(ph, mat), ph, "m-.", lw=1, label="Tatsuuma 2023 form (periodic)")
    ax.set_xlim(10, 1e6)
    ax.set_xlabel("largest P = <F_blockmax>/S0 reached [Pa]")
    ax.set_ylabel("filling factor phi (control cylinder)")
    ax.legend(fontsize=6)
    ax.set_title("M3 compression")
    bx.axhline(ref["S_growth"]["value"], color="k", lw=0.8, label="lab: 1.6")
    bx.set_xlabel("P [Pa]")
    bx.set_ylabel("S / S0")
    bx.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def replot(path, folders, mat=None) -> Path:
    """One φ(P) and S/S0 figure of every ``compression_<tag>.csv`` in ``folders`` (several
    sweeps, e.g. a size study and a speed study, side by side)."""
    from .common import read_csv

    curves = {}
    for folder in folders:
        for f in sorted(Path(folder).glob("compression_*.csv")):
            curves[f.stem[len("compression_"):]] = read_csv(f)
    if not curves:
        raise ValueError(f"compress.replot: no compression_*.csv in {list(map(str, folders))}")
    plot(path, curves, mat)
    return Path(path)
