/* -*- c++ -*- ----------------------------------------------------------
   dustagg: pair style jkr/dt (LAMMPS adapter).

   JKR adhesion with Dominik-Tielens hysteresis (forms at delta >= 0, breaks at delta < -deltac),
   asperity loss at contact creation and weak normal damping for atom_style sphere; with fix
   rolling/dt also rolling, sliding and twisting on contact pointers. Physics: kernels/.
   This class parses coefficients, owns the neighbor list and the contact store, and sums.
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(jkr/dt,PairJKRDT);
// clang-format on
#else

#ifndef DUSTAGG_PAIR_JKR_DT_H
#define DUSTAGG_PAIR_JKR_DT_H

#include "pair.h"
#include "fix_rolling_dt.h" // FixRollingDT::ParamCache (the threads' caches)

#include "adapter.h"
#include "contact.h"
#include "pair_loop.h"
#include "material.h"

#include <vector>

namespace LAMMPS_NS {

class FixJKRDTStore;
struct PairJKRDTLoopHost; // pair_jkr_dt_host.h

class PairJKRDT : public Pair {
 public:
  PairJKRDT(class LAMMPS *);
  ~PairJKRDT() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void *extract(const char *, int &) override;
  double memory_usage() override;
  // ghosts' velocities and kick-order names while the asperity kicks are resolved
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  void forward_kick_state(double *name);

  // for the computes, the wall fix and fix rolling/dt
  FixJKRDTStore *store() const { return fix_store; }
  const dustagg::GrainMaterial &material(int type) const { return coeffs.material(type); }
  const dustagg::MixedMaterial &mixed(int itype, int jtype) const { return mix[itype][jtype]; }
  const dustagg::NormalOptions &normal_options() const { return loop.opt; }
  double start_overlap() const { return loop.start_overlap; }
  void set_rolling(FixRollingDT *f) { rolling = f; }
  FixRollingDT *rolling_fix() const { return rolling; }
  // the host's unit system (kernels/adapter.h: presets and SI defaults)
  dustagg::adapter::HostUnits units() const;

 protected:
  dustagg::adapter::PairSettings set;      // pair_style options (kernels/adapter.h)
  dustagg::adapter::PairCoeffs coeffs;     // materials per type, gamma_ij
  dustagg::adapter::FrictionRecord restart_friction; // fix rolling/dt of a restart file read
  dustagg::MixedMaterial **mix;
  double *maxrad;       // largest radius of each type
  dustagg::jkr::Scales **scale_max; // contact scales of two grains of radius maxrad (cache)
  FixJKRDTStore *fix_store;
  FixRollingDT *rolling;
  double *minrad, *maxrho; // smallest radius and largest density of each type (dt check)
  int setup_checked, warned_valid, warned_create;
  // the pair loop (kernels/pair_loop.h): normal options, start_overlap, validity maxima, kicks
  dustagg::PairLoop loop;
  double *fwd_name; // per-atom names sent with the velocities (forward_kick_state)
  // friction-parameter caches of the threads after the first (pair jkr/dt/omp): kept from step
  // to step, emptied at every init (a new fix rolling/dt or new coefficients)
  std::vector<FixRollingDT::ParamCache> thread_caches;

  void allocate();
  // threads of the neighbour loop (kernels/pair_loop.h PairLoop::run): 1, jkr/dt/omp more
  virtual int threads() { return 1; }
  // the loop on threads() > 1 threads (pair jkr/dt/omp; hosts: one per thread)
  virtual void threaded_loop(PairJKRDTLoopHost *hosts, int nthreads,
                             const dustagg::Atoms<tagint> &at, dustagg::ContactStore &st,
                             const dustagg::PairLoop::HalfList &list);
  void check_setup();
  void check_validity();
};

}    // namespace LAMMPS_NS

#endif
#endif
