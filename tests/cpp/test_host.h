// What several kernel tests share: the serial test host of PairLoop and WallContacts
// (kernels/pair_loop.h, wall_contacts.h: no ghosts, no friction, errors throw), the silica
// grain material (contact-model.md section 5), the pair loop's per-type tables of one grain
// type and a byte stream for restart round trips.
#pragma once

#include "adapter.h"
#include "pair_loop.h"
#include "wall_contacts.h"

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace dustagg {
namespace test {

const GrainMaterial SILICA = {0.025, 5.4e10, 0.17};

struct Host {
  MixedMaterial wall_mix = mix_wall(SILICA, SILICA);
  const friction::Params *friction(int, int, const jkr::Scales &) { return nullptr; }
  const friction::Params *friction(const MixedMaterial &, double, int) { return nullptr; }
  MixedMaterial mixed(int) { return wall_mix; }
  void start_overlap_error(int64_t, int64_t, double, double, double)
  {
    throw std::runtime_error("start overlap");
  }
  void capacity_error(int) { throw std::runtime_error("capacity"); }
  void one_sided_error(int64_t, int64_t) { throw std::runtime_error("one-sided"); }
  void sum_over_ranks(double *, int) {}
  void forward(double **, double *) {}
};

// the per-type tables a host gives PairLoop (2 x 2: one grain type, 1, as LAMMPS numbers
// types), for grains of one material and radius r0; the cutoff is the hosts' interaction range
// (as their init_one)
struct TypeTables {
  MixedMaterial mixtab[2][2];
  MixedMaterial *mixrow[2];
  jkr::Scales sctab[2][2];
  jkr::Scales *scrow[2];
  double cut[2][2];
  double *cutrow[2];
  double maxrad[2];
  TypeTables(const MixedMaterial &mm, double r0)
  {
    const jkr::Scales s = jkr::scales(mm.jkr, r0 / 2);
    const double c = adapter::interaction_range(r0, r0, s);
    for (int a = 0; a < 2; ++a) {
      for (int b = 0; b < 2; ++b) {
        mixtab[a][b] = mm;
        sctab[a][b] = s;
        cut[a][b] = c * c;
      }
      mixrow[a] = mixtab[a];
      scrow[a] = sctab[a];
      cutrow[a] = cut[a];
      maxrad[a] = r0;
    }
  }
  void attach(PairLoop &loop)
  {
    loop.cutsq = cutrow;
    loop.mix = mixrow;
    loop.scale_max = scrow;
    loop.maxrad = maxrad;
  }
};

// a byte stream as a host's fread would deliver it (restart round trips)
struct Bytes {
  std::vector<char> data;
  size_t at = 0;
  void put(const void *p, size_t n)
  {
    const char *c = static_cast<const char *>(p);
    data.insert(data.end(), c, c + n);
  }
  bool operator()(void *dst, size_t n)
  {
    if (at + n > data.size()) return false;
    std::memcpy(dst, &data[at], n);
    at += n;
    return true;
  }
};

} // namespace test
} // namespace dustagg
