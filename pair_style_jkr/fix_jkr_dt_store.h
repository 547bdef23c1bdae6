/* -*- c++ -*- ----------------------------------------------------------
   dustagg: per-contact store of the jkr/dt contact model (LAMMPS adapter).

   One record per contact, kept on both atoms of the contact in the canonical orientation of
   the pair (kernels/contact.h: Record), so it travels with either atom between MPI ranks and
   into restart files, and survives any neighbor-list rebuild (a step updates the copy of the
   lower-ID atom, the other is brought up to date before it is read or moved:
   kernels/contact_store.h). The pair style uses a newton-off
   half list: a contact whose atoms sit on two ranks is evaluated on both, each rank updating
   the copy of its own atom, so no reverse communication of history is ever needed and the
   result does not depend on newton_pair. Also keeps the cumulative dissipated energy per
   channel (restart-safe) of all grain-grain contacts.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(JKR/DT/STORE,FixJKRDTStore);
// clang-format on
#else

#ifndef DUSTAGG_FIX_JKR_DT_STORE_H
#define DUSTAGG_FIX_JKR_DT_STORE_H

#include "fix.h"

#include "contact_store.h"

namespace LAMMPS_NS {

class FixJKRDTStore : public Fix {
 public:
  static constexpr int NREC = dustagg::Record::SIZE;
  static constexpr int NCH = dustagg::Energy::COUNT;

  FixJKRDTStore(class LAMMPS *, int, char **);
  ~FixJKRDTStore() override;
  int setmask() override;
  void init() override;

  // per-atom arrays: migration, sorting, restart
  double memory_usage() override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  // the store, as the pair style and the computes use it (kernels/contact_store.h)
  int capacity() const { return cs.capacity(); }
  dustagg::ContactStore &contacts() { return cs; }
  int count(int i) const { return cs.count(i); }
  double total_dissipated(int channel); // summed over ranks
  double total_elastic(int channel);

 private:
  dustagg::ContactStore cs;
};

}    // namespace LAMMPS_NS

#endif
#endif
