/* -*- c++ -*- ----------------------------------------------------------
   dustagg: pair style jkr/dt/omp, the threaded pair jkr/dt (LAMMPS adapter).

   The same pair, its neighbour loop on comm->nthreads OpenMP threads (`package omp N`,
   `-pk omp N`, or OMP_NUM_THREADS; `-sf omp` / `suffix omp` pick this style for jkr/dt).
   The threaded loop is kernels/pair_loop.h PairLoop::run: results bit-identical to jkr/dt,
   whatever the thread count (docs/contact-model.md, "Threads").
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(jkr/dt/omp,PairJKRDTOMP);
// clang-format on
#else

#ifndef DUSTAGG_PAIR_JKR_DT_OMP_H
#define DUSTAGG_PAIR_JKR_DT_OMP_H

#include "pair_jkr_dt.h"

namespace LAMMPS_NS {

class PairJKRDTOMP : public PairJKRDT {
 public:
  PairJKRDTOMP(class LAMMPS *);
  void init_style() override;

 protected:
  int threads() override;
  void threaded_loop(PairJKRDTLoopHost *hosts, int nthreads, const dustagg::Atoms<tagint> &at,
                     dustagg::ContactStore &st, const dustagg::PairLoop::HalfList &list) override;
};

}    // namespace LAMMPS_NS

#endif
#endif
