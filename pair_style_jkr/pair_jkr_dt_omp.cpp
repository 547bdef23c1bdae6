/* ----------------------------------------------------------------------
   dustagg: pair style jkr/dt/omp (LAMMPS adapter). Everything but the thread count is
   pair jkr/dt's; the threaded loop is kernels/pair_loop.h PairLoop::run.

   The LAMMPS wheel ships the OPENMP package compiled in (package omp, -sf omp, the /omp
   styles) but not its headers (thr_omp.h, fix_omp.h, thr_data.h), so this style does not
   derive from ThrOMP and does not use FixOMP's per-thread force arrays: it takes the thread
   count that `package omp N` sets (comm->nthreads) and keeps its own per-thread sums and
   outcome lists (kernels/pair_loop.h PairLoop::run_threads: continuing contacts summed per
   block and reduced in block order, the rest committed in the serial order of the pairs; on
   steps with energy/virial tallies everything committed in that order). FixOMP does not count
   it as an /omp force style (no Suffix::OMP flag), so it reduces nothing of it.
------------------------------------------------------------------------- */

#include "pair_jkr_dt_omp.h"
#include "pair_jkr_dt_host.h"

#include "comm.h"
#include "error.h"

using namespace LAMMPS_NS;

PairJKRDTOMP::PairJKRDTOMP(LAMMPS *lmp) : PairJKRDT(lmp) {}

void PairJKRDTOMP::init_style()
{
#if !defined(_OPENMP)
  if (comm->me == 0 && comm->nthreads > 1)
    error->warning(FLERR, "pair jkr/dt/omp: plugin built without OpenMP, using 1 thread");
#endif
  PairJKRDT::init_style();
}

int PairJKRDTOMP::threads()
{
#if defined(_OPENMP)
  return comm->nthreads;
#else
  return 1;
#endif
}

// the loop of PairJKRDT::compute on nthreads threads (kernels/pair_loop.h PairLoop::run)
void PairJKRDTOMP::threaded_loop(PairJKRDTLoopHost *hosts, int nthreads,
                                 const dustagg::Atoms<tagint> &at, dustagg::ContactStore &st,
                                 const dustagg::PairLoop::HalfList &list)
{
  const int nlocal = at.nlocal;
  loop.tally_pairs = evflag != 0; // ev_tally_xyz on one thread, in the pairs' order
  loop.run(hosts, nthreads, at, st, list, [&](int i, int j, const dustagg::PairTally &t) {
    if (evflag)
      ev_tally_xyz(i, j, nlocal, 0, t.eel, 0.0, t.fx, t.fy, t.fz, t.delx, t.dely, t.delz);
  });
}
