// One step of the grain-grain contacts on one rank: the body of pair jkr/dt's neighbor loop.
//
// Host-independent (no LAMMPS/LIGGGHTS types, only the C++ standard library). The host pair
// style loops over its newton-off half list and calls PairLoop::pair() for every (i, j); this
// does the rest: canonical orientation (a = lower atom ID), normal and friction evaluation
// (kernels/contact.h), record lookup, creation and mirroring on both atoms (ContactStore),
// the asperity velocity kicks (collected, applied in end()), forces and torques, the energy
// tallies with this rank's share w of the pair, and at the end the sweep of unseen records.
//
// Host hooks (template parameter Host, called only on the rare paths):
//   const friction::Params *friction(int itype, int jtype, const jkr::Scales &s)
//                       the friction parameters of the type pair, or nullptr (no fix rolling/dt)
//   void start_overlap_error(int64_t tag_i, int64_t tag_j, double delta, double delta0,
//                            double rsum)   a new contact too deep at the start of a run
//   void capacity_error(int atom)           ContactStore::add() found the atom full
//   void one_sided_error(int64_t tag_i, int64_t tag_j)   a local pair stored on one atom only
// Each may throw or abort (error->one); if it returns, the pair is skipped.
#pragma once

#include "contact.h"
#include "contact_store.h"
#include "material.h"

#include <cstdint>
#include <cstring>
#include <vector>

namespace dustagg {

// The host's per-atom arrays (row pointers, as LAMMPS and LIGGGHTS keep them).
template <class Tag> struct Atoms {
  double **x, **v, **f, **omega, **torque;
  const double *radius, *rmass;
  const int *type;
  const Tag *tag;
  int nlocal;
};

// What the host needs of one evaluated pair for its virial/energy tally (ev_tally_xyz).
struct PairTally {
  double fx, fy, fz;       // force on i
  double delx, dely, delz; // x_i - x_j
  double eel;              // elastic energy of the contact
};

// Velocity changes of asperity flattening, collected during the loop and applied after it
// (a kick must not change the velocities other pairs of the same step see).
class Kicks {
 public:
  void begin(int nmax)
  {
    if ((int) dv.size() < 3 * nmax) dv.resize(3 * (size_t) nmax);
    kicked = false;
  }
  void add(int a, const double *d, int nlocal)
  {
    if (!kicked) {
      std::memset(dv.data(), 0, 3 * (size_t) nlocal * sizeof(double));
      kicked = true;
    }
    for (int k = 0; k < 3; ++k) dv[3 * (size_t) a + k] += d[k];
  }
  void apply(double **v, int nlocal) const
  {
    if (!kicked) return;
    for (int i = 0; i < nlocal; ++i)
      for (int k = 0; k < 3; ++k) v[i][k] += dv[3 * (size_t) i + k];
  }
  double memory_usage() const { return (double) dv.size() * sizeof(double); }

 private:
  std::vector<double> dv;
  bool kicked = false;
};

class PairLoop {
 public:
  // tables of the host, per type (1..ntypes), set before begin()
  double **cutsq = nullptr;
  MixedMaterial **mix = nullptr;
  jkr::Scales **scale_max = nullptr; // scales of two grains of radius maxrad
  const double *maxrad = nullptr;    // largest radius of each type
  NormalOptions opt;
  // largest overlap (units of delta0) of a new contact at a run's start; < 0: any
  double start_overlap = 2.0;
  // this rank's largest a/R and creation overlap/deltac (validity warnings)
  double max_a_over_R = 0.0, max_create_over_deltac = 0.0;
  Kicks kicks;

  // before the loop: `stepping` false in a host's setup (no time passes)
  void begin(ContactStore &st, int nlocal, int nmax, bool stepping_, double dt_)
  {
    stepping = stepping_;
    dt = dt_;
    for (int k = 0; k < Energy::COUNT; ++k) st.elastic[k] = 0.0;
    st.begin_step(nlocal);
    kicks.begin(nmax);
  }

  // after the loop: records not met (beyond the cutoff r_i + r_j + deltac, skipped before any
  // lookup: broken; partners deleted) are booked as broken; the kicks are applied
  void end(ContactStore &st, double **v, int nlocal)
  {
    st.sweep_unseen(nlocal);
    kicks.apply(v, nlocal);
  }

  // One pair of the half list. Returns true when the pair interacted (out filled).
  template <class Host, class Tag>
  bool pair(Host &host, const Atoms<Tag> &at, ContactStore &st, int i, int j, PairTally &out)
  {
    double **x = at.x;
    const int nlocal = at.nlocal;
    const int itype = at.type[i], jtype = at.type[j];
    const double delx = x[i][0] - x[j][0], dely = x[i][1] - x[j][1], delz = x[i][2] - x[j][2];
    const double rsq = delx * delx + dely * dely + delz * delz;
    if (rsq >= cutsq[itype][jtype]) return false; // beyond any contact's reach: no lookup
    const Tag tagi = at.tag[i], tagj = at.tag[j];
    int si = st.find(i, tagj);
    if (si < 0) { // cheap reject of grains that do not touch
      const double rs = at.radius[i] + at.radius[j];
      if (rsq > rs * rs) return false;
    }
    const bool jlocal = j < nlocal;
    // canonical orientation: a = lower atom ID
    const bool iu = tagi < tagj;
    const int a = iu ? i : j, b = iu ? j : i;
    Grains g;
    const double sg = iu ? 1.0 : -1.0;
    g.dx[0] = sg * delx;
    g.dx[1] = sg * dely;
    g.dx[2] = sg * delz;
    g.vi = at.v[a];
    g.vj = at.v[b];
    g.wi = at.omega[a];
    g.wj = at.omega[b];
    g.ri = at.radius[a];
    g.rj = at.radius[b];
    g.mi = at.rmass[a];
    g.mj = at.rmass[b];

    double scratch[Record::SIZE];
    double *rec = si >= 0 ? st.record(i, si) : scratch;
    Result res;
    const MixedMaterial &mm = mix[itype][jtype];
    const bool mono = g.ri == maxrad[itype] && g.rj == maxrad[jtype];
    const jkr::Scales sc =
        mono ? scale_max[itype][jtype] : jkr::scales(mm.jkr, g.ri * g.rj / (g.ri + g.rj));
    const Status status = evaluate_normal(mm.jkr, sc, opt, g, si >= 0, rec, res, !stepping);
    if (status == Status::APART) return false;
    if (status == Status::CREATED) {
      const double dcr = rec[Record::DELTA];
      if (!stepping && start_overlap > 0.0 && dcr > start_overlap * sc.delta0) {
        host.start_overlap_error(tagi, tagj, dcr, sc.delta0, g.ri + g.rj);
        return false;
      }
      if (stepping && dcr > max_create_over_deltac * sc.deltac)
        max_create_over_deltac = dcr / sc.deltac;
    }
    if (rec[Record::A] > max_a_over_R * sc.R) max_a_over_R = rec[Record::A] / sc.R;
    // tangential dofs on the same record (kernels/contact.h)
    if (const friction::Params *fp = host.friction(itype, jtype, sc))
      evaluate_pair_friction(*fp, status, stepping, dt, g, rec, res);

    const double w = jlocal ? 1.0 : 0.5; // this rank's share of the pair
    double *dis = st.dissipated;
    int sj = jlocal ? st.find(j, tagi) : -1;
    if (status == Status::BROKEN) {
      dis[Energy::D_BREAK] += w * res.e[Energy::D_BREAK];
      for (int k = Energy::D_ROLL; k <= Energy::D_TWIST; ++k) dis[k] += w * res.e[k];
      st.remove(i, si);
      if (sj >= 0) st.remove(j, sj);
      return false;
    }

    if (status == Status::CREATED) {
      si = st.add(i, tagj);
      if (si < 0) {
        host.capacity_error(i);
        return false;
      }
      std::memcpy(st.record(i, si), scratch, sizeof(scratch));
      rec = st.record(i, si);
      if (jlocal) {
        sj = st.add(j, tagi);
        if (sj < 0) {
          host.capacity_error(j);
          return false;
        }
      }
      if (res.dvi[0] != 0.0 || res.dvi[1] != 0.0 || res.dvi[2] != 0.0) {
        if (a < nlocal) kicks.add(a, res.dvi, nlocal);
        if (b < nlocal) kicks.add(b, res.dvj, nlocal);
      }
    } else {
      st.mark(i, si);
    }
    if (jlocal) {
      if (sj < 0) {
        host.one_sided_error(tagi, tagj);
        return false;
      }
      std::memcpy(st.record(j, sj), rec, Record::SIZE * sizeof(double));
      st.mark(j, sj);
    }

    // forces and torques (res.f acts on a, -res.f on b)
    const double fi = iu ? 1.0 : -1.0;
    const double fx = fi * res.f[0], fy = fi * res.f[1], fz = fi * res.f[2];
    double **f = at.f, **torque = at.torque;
    f[i][0] += fx;
    f[i][1] += fy;
    f[i][2] += fz;
    const double *ti = iu ? res.ti : res.tj, *tj = iu ? res.tj : res.ti;
    torque[i][0] += ti[0];
    torque[i][1] += ti[1];
    torque[i][2] += ti[2];
    if (jlocal) {
      f[j][0] -= fx;
      f[j][1] -= fy;
      f[j][2] -= fz;
      torque[j][0] += tj[0];
      torque[j][1] += tj[1];
      torque[j][2] += tj[2];
    }

    for (int k = 0; k < Energy::FIRST_DISSIPATED; ++k) st.elastic[k] += w * res.e[k];
    dis[Energy::D_BREAK] += w * res.e[Energy::D_BREAK];
    dis[Energy::D_ASPERITY] += w * res.e[Energy::D_ASPERITY];
    if (stepping) dis[Energy::D_DAMPING] += w * res.e[Energy::D_DAMPING] * dt;
    for (int k = Energy::D_ROLL; k <= Energy::D_TWIST; ++k) dis[k] += w * res.e[k];

    out.fx = fx;
    out.fy = fy;
    out.fz = fz;
    out.delx = delx;
    out.dely = dely;
    out.delz = delz;
    double eel = 0.0;
    for (int k = 0; k < Energy::FIRST_DISSIPATED; ++k) eel += res.e[k];
    out.eel = eel;
    return true;
  }

 private:
  bool stepping = true;
  double dt = 0.0;
};

} // namespace dustagg
