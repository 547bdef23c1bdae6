/* -*- c++ -*- ----------------------------------------------------------
   dustagg: fix rolling/dt — rolling, sliding and twisting on contact pointers (Wada et al.
   2007; Dominik & Tielens 1995-1997) for the contacts of pair jkr/dt and fix wall/jkr/dt.

   fix ID all rolling/dt [roll on|off] [slide on|off] [twist on|off] [xi_crit default|VALUE]
                         [stiffness dt|seizinger2012] [scale_with_a yes|no]
                         [roll_scale X] [slide_scale X] [twist_scale X]

   The fix only parses the options and builds friction::Params (per type pair and radius,
   cached); the per-contact work happens inside the pair's and the wall fix's loops through
   kernels/contact.h (evaluate_pair_friction / evaluate_wall_friction), and the state lives in
   the pair's contact records (Record::NI, NJ, PHI): one store. Applies to every contact of
   the pair style (the group is not used). Outputs: global scalar = the recommended timestep
   (friction::recommended_dt, smallest grain of each type); global vector (6) = elastic energy
   of rolling, sliding, twisting now and cumulative energy dissipated by rolling, sliding,
   twisting (grain-grain and walls; the same numbers as compute jkr/dt/energy 2-4 and 8-10).
   Docs: docs/friction.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(rolling/dt,FixRollingDT);
// clang-format on
#else

#ifndef DUSTAGG_FIX_ROLLING_DT_H
#define DUSTAGG_FIX_ROLLING_DT_H

#include "fix.h"

#include "friction.h"
#include "material.h"

#include <vector>

namespace LAMMPS_NS {

class PairJKRDT;

class FixRollingDT : public Fix {
 public:
  // Params for one (type pair, reduced radius); rebuilt when R changes (polydisperse grains)
  struct ParamCache {
    double R = -1.0;
    dustagg::friction::Params p;
  };

  FixRollingDT(class LAMMPS *, int, char **);
  ~FixRollingDT() override;
  int setmask() override;
  void init() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  void *extract(const char *, int &) override;

  const dustagg::friction::Options &options() const { return opt; }
  // grain-grain contact of types itype, jtype with the JKR scales s (of its reduced radius),
  // from the cache `mine` (cache_size() entries): the fix's own_cache() for the serial pair,
  // one per further thread of pair jkr/dt/omp, whose threads may not share the fix's
  const dustagg::friction::Params &pair_params(int itype, int jtype,
                                               const dustagg::jkr::Scales &s, ParamCache *mine)
  {
    ParamCache &c = mine[itype * ntypes1 + jtype];
    if (c.R != s.R) build(c, *mixed[itype * ntypes1 + jtype], s);
    return c.p;
  }
  int cache_size() const { return ntypes1 * ntypes1; }
  ParamCache *own_cache() { return cache.data(); } // the fix's (first thread, serial pair)
  // any other contact (walls): material m, radius R, the caller's cache entry
  const dustagg::friction::Params &params(const dustagg::MixedMaterial &m, double R,
                                          ParamCache &c)
  {
    if (c.R != R) build(c, m, dustagg::jkr::scales(m.jkr, R));
    return c.p;
  }

 private:
  dustagg::friction::Options opt;
  int xi_default; // xi_crit = 2 nm converted by the pair's from_si at init
  PairJKRDT *pair;
  int ntypes1;
  std::vector<ParamCache> cache;
  std::vector<const dustagg::MixedMaterial *> mixed;
  double dt_recommended;
  void build(ParamCache &c, const dustagg::MixedMaterial &m, const dustagg::jkr::Scales &s);
  double channel_total(int channel);
};

}    // namespace LAMMPS_NS

#endif
#endif
