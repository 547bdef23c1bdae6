/* -*- c++ -*- ----------------------------------------------------------
   dustagg: the hooks of pair jkr/dt's pair loop (kernels/pair_loop.h), shared by the serial
   loop (pair_jkr_dt.cpp) and the threaded one of pair jkr/dt/omp (pair_jkr_dt_omp.cpp).
------------------------------------------------------------------------- */

#ifndef DUSTAGG_PAIR_JKR_DT_HOST_H
#define DUSTAGG_PAIR_JKR_DT_HOST_H

#include "pair_jkr_dt.h"
#include "fix_rolling_dt.h"

#include "error.h"

#include "adapter.h"

#include <mpi.h>

namespace LAMMPS_NS {

// the hooks of the pair loop (kernels/pair_loop.h): friction parameters and error messages
struct PairJKRDTLoopHost {
  PairJKRDT *pair;
  MPI_Comm world;
  FixRollingDT *rolling;
  Error *error;
  const tagint *tag;
  double start_overlap;
  // the cache of the friction parameters: the fix's for the first thread (the serial pair),
  // their own for the other threads of pair jkr/dt/omp (the fix's cache is rebuilt on a
  // change of radius; the parameters themselves are the same function of the type pair and
  // the scales)
  FixRollingDT::ParamCache *cache;
  const dustagg::friction::Params *friction(int itype, int jtype, const dustagg::jkr::Scales &s)
  {
    return rolling ? &rolling->pair_params(itype, jtype, s, cache) : nullptr;
  }
  // the messages are the kernel's (kernels/adapter.h), the same in every host
  void start_overlap_error(int64_t ti, int64_t tj, double dcr, double delta0, double rsum)
  {
    error->one(FLERR, dustagg::adapter::start_overlap_message(ti, tj, dcr, delta0, rsum,
                                                              start_overlap));
  }
  void capacity_error(int i)
  {
    error->one(FLERR, dustagg::adapter::capacity_message(tag[i], capacity));
  }
  void one_sided_error(int64_t ti, int64_t tj)
  {
    error->one(FLERR, dustagg::adapter::one_sided_message(ti, tj));
  }
  void sum_over_ranks(double *x, int n) { MPI_Allreduce(MPI_IN_PLACE, x, n, MPI_DOUBLE, MPI_SUM, world); }
  void forward(double **, double *name) { pair->forward_kick_state(name); }
  int capacity;
};

} // namespace LAMMPS_NS

#endif
