"""A collision's initial condition: two aggregates, oriented, aimed, and placed at contact.

From a state point (:mod:`dustagg.campaign.statepoint`) :func:`collision_setup` builds (or
loads) the two aggregates, rotates each by a uniform random rotation drawn from
``orientation_seed``, offsets aggregate 2 by the impact parameter
``b = (b/b_max) (R_out,1 + R_out,2)`` along +y, gives the two the relative velocity Δv along x
(aggregate 1 moves to +x, aggregate 2 to -x) in the centre-of-mass frame, and places them
*just out of contact* on their approach line: the x offset is solved exactly so that the
minimum surface gap between any monomer of 1 and any monomer of 2 equals ``gap``
(:func:`first_contact_offset`). Nothing is spent simulating an empty approach.

If no monomer of 1 overlaps any monomer of 2 in the yz projection (inflated by ``gap``), the
straight paths never bring them into contact: the collision is a geometric miss and
:attr:`CollisionSetup.geometric_miss` is True.

Before that, each aggregate is relaxed (``numerical.relax``, default ``"delta0"``): scaled so that
its touching monomers overlap by the JKR equilibrium delta0 (:func:`relaxed`).

Atoms 1..N1 are aggregate 1, N1+1..N1+N2 aggregate 2 (all of type 1).
"""

from __future__ import annotations

import copy
import hashlib
import inspect
import json
import math
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from ..materials import Material, contact_scales, get_material
from .statepoint import StatePointError

__all__ = ["PlacementError", "CollisionSetup", "first_contact_offset", "min_surface_gap",
           "collision_setup", "load_aggregate", "build_aggregate", "relative_velocity",
           "DEFAULT_GAP_R0"]

#: default surface gap at the start, in units of the monomer radius
DEFAULT_GAP_R0 = 0.02


class PlacementError(ValueError):
    """The collision cannot be set up as asked (message names the parameter and value)."""


def relative_velocity(sp: dict, material: Material, n1: int, n2: int) -> float:
    """Δv [m/s] of a state point: ``dv`` itself, or from ``E/(N E_br)`` with
    ``E = ½ m_µ Δv²``, ``m_µ = m1 m2 / (m1 + m2)`` (``docs/contact-model.md`` s.6)."""
    if "dv" in sp:
        return float(sp["dv"])
    m0 = material.monomer_mass
    m1, m2 = n1 * m0, n2 * m0
    E = float(sp["E_over_N_Ebr"]) * (n1 + n2) * material.E_br(sp.get("E_br_convention", "a"))
    return math.sqrt(2.0 * E * (m1 + m2) / (m1 * m2))


def build_aggregate(entry: dict, material: Material):
    """Aggregate of a ``{"builder": name, "params": {...}}`` entry (dustagg.aggregates)."""
    from ..aggregates.builders import BUILDERS

    name = entry["builder"]
    if name not in BUILDERS:
        raise StatePointError(f"collision_setup: aggregates[].builder = {name!r} is not one of "
                              f"{sorted(BUILDERS)}")
    params = dict(entry.get("params") or {})
    fn = BUILDERS[name]
    try:
        sig = inspect.signature(fn).parameters
    except (TypeError, ValueError):  # pragma: no cover
        sig = {}
    # the monomers are the material's unless the builder params say otherwise
    if "r0" in sig:
        params.setdefault("r0", material.r0)
    if "density" in sig:
        params.setdefault("density", material.rho)
    if "progress" in sig:
        params.setdefault("progress", False)
    # a seeded builder is deterministic: the collisions of a grid that share an aggregate (the
    # impact parameters and orientations of one pair) build it once per process
    key = None
    if params.get("seed") is not None:
        key = (name, json.dumps(params, sort_keys=True, default=repr))
        if key in _BUILT:
            _BUILT.move_to_end(key)
            return copy.deepcopy(_BUILT[key])
    try:
        agg = fn(**params)
    except TypeError as exc:
        raise StatePointError(f"collision_setup: builder {name!r} params {entry.get('params')} "
                              f"rejected: {exc}") from None
    if key is not None:
        _BUILT[key] = copy.deepcopy(agg)
        while len(_BUILT) > _BUILT_MAX:
            _BUILT.popitem(last=False)
    return agg


#: seeded aggregates built in this process (least recently used dropped beyond _BUILT_MAX)
_BUILT: "OrderedDict[tuple, object]" = OrderedDict()
_BUILT_MAX = 16


def load_aggregate(entry: dict):
    """Aggregate of a ``{"file": path, "sha256": hex}`` entry; the file content must match
    the digest (a changed file would silently change the run). ``.data`` files are read
    with :func:`dustagg.aggregates.io.read_lammps_data`; ``.json`` files hold
    ``{"positions": [[x, y, z], ...], "radii": [...]}`` (metres)."""
    from ..aggregates.core import Aggregate

    path = Path(entry["file"])
    if not path.is_file():
        raise PlacementError(f"collision_setup: aggregate file {path} does not exist")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    if digest != entry["sha256"]:
        raise PlacementError(f"collision_setup: aggregate file {path} has sha256 {digest}, the "
                             f"state point expects {entry['sha256']} (file changed since the "
                             "campaign was made)")
    if path.suffix == ".json":
        d = json.loads(path.read_text())
        return Aggregate(np.asarray(d["positions"], float), np.asarray(d["radii"], float),
                         density=d.get("density", 2650.0), kind=d.get("kind", "file"))
    from ..aggregates import io as agg_io

    aggs = agg_io.read_lammps_data(path).aggregates()
    if len(aggs) != 1:
        raise PlacementError(f"collision_setup: aggregate file {path} holds {len(aggs)} "
                             "aggregates (atom types); one is needed per entry")
    return aggs[0]


def _aggregate(entry, material):
    if "builder" in entry:
        return build_aggregate(entry, material)
    return load_aggregate(entry)


def first_contact_offset(p1, r1, p2, r2, gap: float = 0.0):
    """Smallest x offset X at which aggregate 2 (``p2 + (X, 0, 0)``), coming from +x, is
    still ``gap`` away from aggregate 1: ``X = max_ij [x1_i - x2_j + sqrt((r_i+r_j+gap)² -
    ρ_ij²)]`` over pairs whose yz distance ρ_ij < r_i + r_j + gap (found with a KD-tree).

    Returns
    -------
    float or None
        The offset, or None when no pair overlaps in projection (the paths never meet).
    """
    p1, p2 = np.asarray(p1, float), np.asarray(p2, float)
    r1, r2 = np.asarray(r1, float), np.asarray(r2, float)
    reach = float(r1.max() + r2.max() + gap)
    t1, t2 = cKDTree(p1[:, 1:]), cKDTree(p2[:, 1:])
    cand = t1.sparse_distance_matrix(t2, reach, output_type="ndarray")
    if len(cand) == 0:
        return None
    i, j = cand["i"], cand["j"]
    s = r1[i] + r2[j] + gap
    rho2 = ((p1[i, 1:] - p2[j, 1:]) ** 2).sum(axis=1)
    ok = rho2 < s * s
    if not np.any(ok):
        return None
    i, j, s, rho2 = i[ok], j[ok], s[ok], rho2[ok]
    return float(np.max(p1[i, 0] - p2[j, 0] + np.sqrt(s * s - rho2)))


def min_surface_gap(p1, r1, p2, r2) -> float:
    """Minimum surface distance ``min_ij |x_i - x_j| - r_i - r_j`` between two monomer sets."""
    p1, p2 = np.asarray(p1, float), np.asarray(p2, float)
    r1, r2 = np.asarray(r1, float), np.asarray(r2, float)
    k = min(8, len(p2))
    d, j = cKDTree(p2).query(p1, k=k)
    d, j = np.reshape(d, (len(p1), k)), np.reshape(j, (len(p1), k))
    return float(np.min(d - r1[:, None] - r2[j]))


@dataclass
class CollisionSetup:
    """Initial condition of one collision (SI units; see module docstring).

    Attributes
    ----------
    positions, velocities : ndarray, shape (N, 3)
    radii, masses : ndarray, shape (N,)
    n1, n2 : int
    r_out : tuple of float          R_out of the two aggregates
    phi_sigma : tuple of float      initial φ_σ of the two aggregates
    b : float                       impact parameter [m]
    dv : float                      relative velocity [m/s]
    gap : float                     requested minimum surface gap [m]
    x_offset : float or None        x offset of aggregate 2's centre of mass from 1's
    geometric_miss : bool
    """

    positions: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray
    masses: np.ndarray
    density: float
    n1: int
    n2: int
    r_out: tuple
    phi_sigma: tuple
    b: float
    dv: float
    gap: float
    x_offset: float | None
    geometric_miss: bool
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.n1 + self.n2

    def ids(self) -> np.ndarray:
        return np.arange(1, self.n + 1)

    def summary(self) -> dict:
        """JSON-able description (for ``setup.json`` of the run folder)."""
        return {"N1": self.n1, "N2": self.n2, "R_out": list(self.r_out),
                "phi_sigma": list(self.phi_sigma), "b": self.b, "dv": self.dv, "gap": self.gap,
                "x_offset": self.x_offset, "geometric_miss": self.geometric_miss,
                "density": self.density, **self.info}

    def write_data(self, path) -> Path:
        """Write the LAMMPS data file (atom_style sphere, with Velocities) atomically, via
        :func:`dustagg.aggregates.io.write_lammps_data`."""
        from ..aggregates import io as agg_io

        n1 = self.n1
        parts = [(self.positions[:n1], self.radii[:n1]), (self.positions[n1:], self.radii[n1:])]
        return agg_io.write_lammps_data(
            path, parts, density=self.density,
            velocities=[self.velocities[:n1], self.velocities[n1:]],
            title=f"dustagg collision: N1={self.n1} N2={self.n2} b={self.b:.6g} m "
                  f"dv={self.dv:.6g} m/s (aggregate 1 = type 1, 2 = type 2)")


def relaxed(agg, material: Material):
    """The aggregate with its touching monomers at the JKR equilibrium overlap delta0 instead of
    delta = 0 (builders make them touch exactly): scaled about its centre by
    1 - delta0/(2 r), exact for every contact of a monodisperse aggregate (r = its mean monomer
    radius). Unrelaxed, each contact starts 0.61 Fc deltac above its minimum and the released
    vibration knocks grains off tree-like aggregates before the weak damping removes it
    (docs/accuracy.md)."""
    r = float(np.mean(agg.radii))
    d0 = contact_scales(r, material.rho, material.gamma, material.E_star, material.nu)["delta0"]
    c = agg.center_of_mass
    return agg.replace(positions=c + (agg.positions - c) * (1.0 - d0 / (2.0 * r)))


def _phi_sigma(agg, seed) -> float:
    from ..aggregates.metrics import ProjectedArea

    return ProjectedArea(rtol=0.01, seed=seed).compute(agg).phi_sigma


def collision_setup(sp: dict, gap: float | None = None) -> CollisionSetup:
    """Initial condition of state point ``sp`` (validated); ``gap`` [m] defaults to
    ``numerical.gap_r0`` (default :data:`DEFAULT_GAP_R0`) times the material's r0."""
    from ..aggregates.core import random_rotation
    from ..aggregates.metrics import r_out

    mat = get_material(sp["material"])
    num = sp.get("numerical", {})
    if gap is None:
        g = num.get("gap_r0", DEFAULT_GAP_R0)
        if isinstance(g, bool) or not isinstance(g, (int, float)) or not (0 < g < 1):
            raise StatePointError(f"collision_setup: numerical.gap_r0 = {g!r} must be a number "
                                  "in (0, 1) (start gap in monomer radii)")
        gap = float(g) * mat.r0
    aggs = [_aggregate(e, mat) for e in sp["aggregates"]]
    for k, a in enumerate(aggs):
        if a.n < 1:
            raise PlacementError(f"collision_setup: aggregates[{k}] has no monomers")
    relax = num.get("relax", "delta0")
    if relax == "delta0":
        aggs = [relaxed(a, mat) for a in aggs]
    elif relax != "none":
        raise StatePointError(f"collision_setup: numerical.relax = {relax!r} must be 'delta0' "
                              "(monomer contacts at the JKR equilibrium overlap) or 'none'")
    rng = np.random.default_rng([int(sp["orientation_seed"]), 0x0D057])
    rot = [random_rotation(rng), random_rotation(rng)]
    a1 = aggs[0].centered().rotated(rot[0])
    a2 = aggs[1].centered().rotated(rot[1])
    ro = (r_out(a1), r_out(a2))
    phis = tuple(_phi_sigma(a, 0) for a in aggs)  # a property of the aggregate, not of b
    b = float(sp["b_over_bmax"]) * (ro[0] + ro[1])
    p1 = a1.positions
    p2 = a2.positions + np.array([0.0, b, 0.0])
    X = first_contact_offset(p1, a1.radii, p2, a2.radii, gap)
    miss = X is None
    if miss:  # never meet: place the bounding spheres gap apart along x (for the record)
        X = ro[0] + ro[1] + gap
    p2 = p2 + np.array([X, 0.0, 0.0])
    m1, m2 = a1.masses, a2.masses
    M1, M2 = m1.sum(), m2.sum()
    dv = relative_velocity(sp, mat, a1.n, a2.n)
    pos = np.vstack([p1, p2])
    mass = np.concatenate([m1, m2])
    pos -= (pos * mass[:, None]).sum(axis=0) / mass.sum()  # centre of mass at the origin
    vel = np.zeros_like(pos)
    vel[: a1.n, 0] = dv * M2 / (M1 + M2)
    vel[a1.n:, 0] = -dv * M1 / (M1 + M2)
    return CollisionSetup(positions=pos, velocities=vel,
                          radii=np.concatenate([a1.radii, a2.radii]), masses=mass,
                          density=float(aggs[0].density), n1=a1.n, n2=a2.n, r_out=ro,
                          phi_sigma=phis, b=b, dv=dv, gap=gap, x_offset=float(X),
                          geometric_miss=miss,
                          info={"kinds": [aggs[0].kind, aggs[1].kind]})
