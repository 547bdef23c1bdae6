/* ----------------------------------------------------------------------
   dustagg: the one registration file of the plugin library dustaggplugin.so.
   Registers every style it ships; LAMMPS loads it with `plugin load dustaggplugin.so`.

   The wheel of LAMMPS ships no lammpsplugin.h, so the registration struct is declared here,
   exactly as in LAMMPS' src/PLUGIN/lammpsplugin.h (doc: Developer_plugins). The version
   string is taken from the running LAMMPS instance.
------------------------------------------------------------------------- */

#include "lammps.h"

#include "compute_jkr_dt.h"
#include "fix_jkr_dt_store.h"
#include "fix_rolling_dt.h"
#include "fix_wall_jkr_dt.h"
#include "pair_jkr_dt.h"
#include "pair_jkr_dt_omp.h"

extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
void lammpsplugin_init(void *, void *, void *);
}

using namespace LAMMPS_NS;

namespace {
Pair *pair_jkr_dt(LAMMPS *lmp) { return new PairJKRDT(lmp); }
Pair *pair_jkr_dt_omp(LAMMPS *lmp) { return new PairJKRDTOMP(lmp); }
template <class T> Fix *make_fix(LAMMPS *lmp, int narg, char **arg) { return new T(lmp, narg, arg); }
template <class T> Compute *make_compute(LAMMPS *lmp, int narg, char **arg)
{
  return new T(lmp, narg, arg);
}

const char INFO[] = "dustagg " DUSTAGG_VERSION
                    ": Dominik-Tielens JKR contacts with rolling, sliding and twisting";
const char AUTHOR[] = "dustagg developers";
}    // namespace

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto reg = (lammpsplugin_regfunc) regfunc;
  lammpsplugin_t p;
  p.version = static_cast<LAMMPS *>(lmp)->version;
  p.info = INFO;
  p.author = AUTHOR;
  p.handle = handle;

  p.style = "pair";
  p.name = "jkr/dt";
  p.creator.v1 = (lammpsplugin_factory1 *) &pair_jkr_dt;
  (*reg)(&p, lmp);

  p.name = "jkr/dt/omp"; // the threaded pair (package omp N, -sf omp)
  p.creator.v1 = (lammpsplugin_factory1 *) &pair_jkr_dt_omp;
  (*reg)(&p, lmp);

  p.style = "fix";
  p.name = "JKR/DT/STORE";
  p.creator.v2 = (lammpsplugin_factory2 *) &make_fix<FixJKRDTStore>;
  (*reg)(&p, lmp);

  p.name = "wall/jkr/dt";
  p.creator.v2 = (lammpsplugin_factory2 *) &make_fix<FixWallJKRDT>;
  (*reg)(&p, lmp);

  p.name = "rolling/dt";
  p.creator.v2 = (lammpsplugin_factory2 *) &make_fix<FixRollingDT>;
  (*reg)(&p, lmp);

  p.style = "compute";
  p.name = "jkr/dt/energy";
  p.creator.v2 = (lammpsplugin_factory2 *) &make_compute<ComputeJKRDTEnergy>;
  (*reg)(&p, lmp);

  p.name = "jkr/dt/local";
  p.creator.v2 = (lammpsplugin_factory2 *) &make_compute<ComputeJKRDTLocal>;
  (*reg)(&p, lmp);

  p.name = "jkr/dt/coord";
  p.creator.v2 = (lammpsplugin_factory2 *) &make_compute<ComputeJKRDTCoord>;
  (*reg)(&p, lmp);
}
