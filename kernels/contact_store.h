// The per-atom contact store of the jkr/dt model: one record per contact, on both atoms.
//
// Host-independent (no LAMMPS/LIGGGHTS types, only the C++ standard library). The host's fix
// (pair_style_jkr/fix_jkr_dt_store, liggghts/ FixJKRDTStoreLG) forwards its per-atom callbacks
// (grow/copy/set arrays, pack/unpack exchange and restart) here and turns the error codes into
// its own error messages. Grain-grain records are kept in the canonical orientation of the pair
// (kernels/contact.h: Record), so the same bytes sit on both atoms of a contact.
//
// One copy per step: the pair loop evaluates a contact of two local atoms on the copy of the
// lower-ID atom (its authority) and leaves the other copy (its mirror) as it was; it notes, on
// the authority's slot, the mirror atom's local index (peer), and at the end of its step the
// atoms' IDs (mirrors_pending). The mirrors are brought up to date (sync_mirrors: one lookup
// and one copy per local contact) before anything reads or moves them: the first copy(),
// pack() or pack_restart() after a step, i.e. before the first index changes (migration,
// sorting, deletion) and before a restart is written; and, for the contacts the step did not
// meet, inside sweep_unseen(). A contact whose atoms sit on two ranks (or a periodic image)
// has one copy on each rank, each its own authority, as before. So both copies are equal
// wherever they are read, and a step costs one lookup and one write per contact.
//
// Per-atom buffer (exchange; a restart entry is the same after one leading count):
//   [n, id_1, rec_1 (Record::SIZE values), ..., id_n, rec_n]
// A partner ID is written as its int64 bit pattern (IdCodec::BITS, LAMMPS' ubuf convention)
// or as its value (IdCodec::VALUE, LIGGGHTS' int tags: exact in a double). Each host keeps its
// own codec so that existing restart files read back unchanged.
#pragma once

#include "contact.h"

#include <cstdint>
#include <cstring>
#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace dustagg {

// An allocator whose resize() leaves new elements default-initialised (for double, char and
// int64_t: no write at all), so that a vector of capacity slots costs only the pages it uses.
// The contact store reads a slot only below its atom's count, so its slots need no zeros; a
// host grows the store to LAMMPS' atom->nmax (16384 atoms at first: with 16 slots 31 MB that
// std::vector would zero, ~5 ms at every start of a small run).
template <class T> struct DefaultInitAllocator : std::allocator<T> {
  template <class U> struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  using std::allocator<T>::allocator;
  DefaultInitAllocator() = default;
  template <class U> DefaultInitAllocator(const DefaultInitAllocator<U> &) noexcept {}
  template <class U> void construct(U *p) noexcept { ::new (static_cast<void *>(p)) U; }
  template <class U, class... Args> void construct(U *p, Args &&...args)
  {
    ::new (static_cast<void *>(p)) U(std::forward<Args>(args)...);
  }
};
template <class T> using UninitVector = std::vector<T, DefaultInitAllocator<T>>;

enum class IdCodec { BITS, VALUE };

class ContactStore {
 public:
  static constexpr int NREC = Record::SIZE;
  static constexpr int NCH = Energy::COUNT;

  explicit ContactStore(int capacity = 1, IdCodec codec = IdCodec::BITS) :
      maxc(capacity), nmax(0), codec(codec)
  {
    for (int k = 0; k < NCH; ++k) dissipated[k] = elastic[k] = 0.0;
  }

  int capacity() const { return maxc; }
  int allocated() const { return nmax; }

  // ---- per-atom arrays ----
  // n atoms; contents of the first min(n, old) atoms kept; new atoms start empty
  void grow(int n)
  {
    if (n <= nmax) return;
    npartner.resize(n, 0);
    partner.resize((size_t) n * maxc);
    rec.resize((size_t) n * maxc * NREC);
    seen.resize((size_t) n * maxc);
    peer.resize((size_t) n * maxc);
    nmax = n;
  }
  void copy(int i, int j)
  {
    sync_mirrors();
    npartner[j] = npartner[i];
    std::memcpy(&partner[(size_t) j * maxc], &partner[(size_t) i * maxc],
                npartner[i] * sizeof(int64_t));
    std::memcpy(&peer[(size_t) j * maxc], &peer[(size_t) i * maxc], npartner[i] * sizeof(int));
    std::memcpy(record(j, 0), record(i, 0), npartner[i] * NREC * sizeof(double));
  }
  void set(int i) { npartner[i] = 0; }

  // ---- lookup ----
  int count(int i) const { return npartner[i]; }
  int64_t partner_of(int i, int slot) const { return partner[(size_t) i * maxc + slot]; }
  double *record(int i, int slot) { return &rec[((size_t) i * maxc + slot) * NREC]; }
  const double *record(int i, int slot) const { return &rec[((size_t) i * maxc + slot) * NREC]; }
  int find(int i, int64_t tag) const
  {
    const int64_t *p = &partner[(size_t) i * maxc];
    for (int s = 0, n = npartner[i]; s < n; ++s)
      if (p[s] == tag) return s;
    return -1;
  }
  // new slot, marked seen, no peer; -1 when the atom already holds `capacity()` contacts
  int add(int i, int64_t tag)
  {
    const int n = npartner[i];
    if (n >= maxc) return -1;
    partner[(size_t) i * maxc + n] = tag;
    seen[(size_t) i * maxc + n] = 1;
    peer[(size_t) i * maxc + n] = -1;
    ++nseen;
    npartner[i] = n + 1;
    return n;
  }
  // the last slot moves into `slot`
  void remove(int i, int slot)
  {
    const int last = npartner[i] - 1;
    const size_t b = (size_t) i * maxc;
    nseen -= seen[b + slot];
    if (slot != last) {
      partner[b + slot] = partner[b + last];
      std::memcpy(record(i, slot), record(i, last), NREC * sizeof(double));
      seen[b + slot] = seen[b + last];
      peer[b + slot] = peer[b + last];
    }
    npartner[i] = last;
  }
  // the slot is the authority of a contact with local atom p (its mirror's atom), or p = -1:
  // the only copy on this rank (the partner a ghost). Valid while the local indices and the
  // neighbour list stand: the pair loop notes it when the list is rebuilt (LAMMPS reorders,
  // migrates and deletes atoms only then) and at a contact's creation
  void set_peer(int i, int slot, int p) { peer[(size_t) i * maxc + slot] = p; }
  int peer_of(int i, int slot) const { return peer[(size_t) i * maxc + slot]; }

  // ---- one step ----
  void begin_step(int nlocal) // clears the seen marks of local atoms (one contiguous block)
  {
    if (nlocal > 0) std::memset(seen.data(), 0, (size_t) nlocal * maxc);
    nseen = 0;
  }
  // marks slot `slot` of atom i as evaluated this step, standing for `slots` slots (2: the
  // authority of a contact with a local atom, whose mirror counts as met); returns `slots`
  // when it was not marked yet, else 0. The store's count of marked slots is not touched, so
  // that a loop on several threads (PairLoop::run) can mark: the caller adds the total by
  // add_marks() before sweep_unseen()
  int mark_slot(int i, int slot, int slots = 1)
  {
    char &s = seen[(size_t) i * maxc + slot];
    const int fresh = s ? 0 : slots;
    s = (char) slots;
    return fresh;
  }
  void add_marks(long n) { nseen += n; }
  void mark(int i, int slot) { nseen += mark_slot(i, slot); } // both in one (one thread)

  // The step's evaluation is over: the authorities are current, their mirrors not (until
  // sync_mirrors()). `tag`: the IDs of the local atoms (the key of a mirror slot).
  template <class Tag> void mirrors_pending(int nlocal, const Tag *tag)
  {
    if ((int) selftag.size() < nlocal) selftag.resize(nlocal);
    for (int i = 0; i < nlocal; ++i) selftag[i] = tag[i];
    pending_nlocal = nlocal;
    pending = true;
  }
  bool mirrors_are_pending() const { return pending; }
  // Brings every mirror up to date from its authority (the indices of the last step: called
  // before any of them changes). Returns the number of authorities whose mirror is missing
  // (0 unless the store was corrupted).
  long sync_mirrors()
  {
    if (!pending) return 0;
    pending = false;
    long missing = 0;
    for (int i = 0; i < pending_nlocal; ++i)
      for (int s = 0, n = npartner[i]; s < n; ++s) {
        const int p = peer_of(i, s);
        if (p < 0 || p >= pending_nlocal) continue;
        const int sj = find(p, selftag[i]);
        if (sj < 0) {
          ++missing;
          continue;
        }
        std::memcpy(record(p, sj), record(i, s), NREC * sizeof(double));
      }
    return missing;
  }

  // removes the records not evaluated this step (beyond the cutoff: broken, or partner gone),
  // booking their energy like a break; each atom holds half of a contact. Nothing to do (and
  // no pass over the slots) when every slot of the local atoms was marked or added this step.
  // `tag`: the IDs of the atoms (needed only when some slot has a peer). Before the removal
  // the mirrors are brought up to date (sync_mirrors(): the contacts not met are booked by
  // each half from its own copy), and the mirrors of the authorities met count as met. Returns the
  // number of authorities met whose mirror is missing (0 unless the store was corrupted), the
  // IDs of the first in `missing_ids` (when given).
  template <class Tag = int64_t>
  long sweep_unseen(int nlocal, const Tag *tag = nullptr, int64_t *missing_ids = nullptr)
  {
    long total = 0;
    for (int i = 0; i < nlocal; ++i) total += npartner[i];
    if (total == nseen) return 0;
    sync_mirrors();
    long missing = 0;
    if (tag) {
      for (int i = 0; i < nlocal; ++i)
        for (int s = 0, n = npartner[i]; s < n; ++s) {
          const int p = peer_of(i, s);
          if (p < 0 || p >= nlocal) continue;
          const bool met = seen[(size_t) i * maxc + s] != 0;
          const int sj = met ? find(p, (int64_t) tag[i]) : -1;
          if (sj < 0) {
            if (met && missing++ == 0 && missing_ids) {
              missing_ids[0] = tag[i];
              missing_ids[1] = partner_of(i, s);
            }
            continue;
          }
          if (met) seen[(size_t) p * maxc + sj] = 1; // the mirror of a contact met this step
        }
    }
    for (int i = 0; i < nlocal; ++i)
      for (int s = npartner[i] - 1; s >= 0; --s)
        if (!seen[(size_t) i * maxc + s]) {
          book_break(record(i, s), 0.5, dissipated);
          remove(i, s);
        }
    return missing;
  }

  // ---- buffers (exchange; restart = one leading count, then this) ----
  int size_packed(int i) const { return 1 + npartner[i] * (1 + NREC); }
  int maxsize_packed() const { return 1 + maxc * (1 + NREC); }
  int pack(int i, double *buf)
  {
    sync_mirrors();
    int m = 0;
    buf[m++] = npartner[i];
    for (int s = 0; s < npartner[i]; ++s) {
      buf[m++] = encode(partner_of(i, s));
      std::memcpy(&buf[m], record(i, s), NREC * sizeof(double));
      m += NREC;
    }
    return m;
  }
  // values read, or -1 when the buffer holds more contacts than capacity() (atom unchanged;
  // the count is buf[0])
  int unpack(int i, const double *buf)
  {
    int m = 0;
    const int n = static_cast<int>(buf[m++]);
    if (n > maxc) return -1;
    npartner[i] = n;
    for (int s = 0; s < n; ++s) {
      partner[(size_t) i * maxc + s] = decode(buf[m++]);
      peer[(size_t) i * maxc + s] = -1;
      std::memcpy(record(i, s), &buf[m], NREC * sizeof(double));
      m += NREC;
    }
    return m;
  }
  // LAMMPS' per-atom restart entry: [total values including this one, packed atom]
  int pack_restart(int i, double *buf)
  {
    const int m = 1 + pack(i, &buf[1]);
    buf[0] = m;
    return m;
  }
  // `extra` is the atom's restart row, `nth` the index of this fix's entry in it
  int unpack_restart(int i, const double *extra, int nth)
  {
    return unpack(i, &extra[restart_offset(extra, nth) + 1]);
  }
  static int restart_offset(const double *extra, int nth)
  {
    int m = 0;
    for (int k = 0; k < nth; ++k) m += static_cast<int>(extra[m]);
    return m;
  }

  // ---- compute jkr/dt/local: each contact once, from its lower-ID atom in the group ----
  static constexpr int LOCAL_COLUMNS = 5; // id_i, id_j, delta, a, F_n
  template <class Tag>
  int count_local(int nlocal, const Tag *tag, const int *mask, int groupbit) const
  {
    int n = 0;
    for (int i = 0; i < nlocal; ++i)
      if (mask[i] & groupbit)
        for (int s = 0; s < npartner[i]; ++s)
          if (partner_of(i, s) > tag[i]) ++n;
    return n;
  }
  // rows of `array` (count_local() of them)
  template <class Tag>
  void list_local(int nlocal, const Tag *tag, const int *mask, int groupbit, double **array) const
  {
    int m = 0;
    for (int i = 0; i < nlocal; ++i)
      if (mask[i] & groupbit)
        for (int s = 0; s < npartner[i]; ++s)
          if (partner_of(i, s) > tag[i]) {
            const double *r = record(i, s);
            array[m][0] = tag[i];
            array[m][1] = partner_of(i, s);
            array[m][2] = r[Record::DELTA];
            array[m][3] = r[Record::A];
            array[m][4] = r[Record::FN];
            ++m;
          }
  }

  double memory_usage() const
  {
    return (double) nmax *
               (sizeof(int) + maxc * (sizeof(int64_t) + 1 + sizeof(int) + NREC * sizeof(double))) +
           (double) selftag.capacity() * sizeof(int64_t);
  }

  // cumulative dissipated energy of this rank's share, per channel (index: Energy)
  double dissipated[NCH];
  // elastic energy of this rank's share at the last force evaluation
  double elastic[NCH];

 private:
  int maxc, nmax;
  IdCodec codec;
  std::vector<int> npartner;
  UninitVector<int64_t> partner; // slots at and above npartner[i] hold no value
  UninitVector<double> rec;      // maxc * NREC per atom
  UninitVector<char> seen;       // evaluated this step (not communicated): the slots it stands for
  UninitVector<int> peer;        // the mirror's atom of an authority slot, or -1 (set_peer)
  long nseen = 0;          // marked slots of local atoms since begin_step() (sweep_unseen())
  std::vector<int64_t> selftag; // the local atoms' IDs at mirrors_pending()
  int pending_nlocal = 0;
  bool pending = false;         // mirrors not synced since the last step

  double encode(int64_t tag) const
  {
    if (codec == IdCodec::VALUE) return static_cast<double>(tag);
    double d;
    std::memcpy(&d, &tag, sizeof(d));
    return d;
  }
  int64_t decode(double d) const
  {
    if (codec == IdCodec::VALUE) return static_cast<int64_t>(static_cast<int>(d));
    int64_t t;
    std::memcpy(&t, &d, sizeof(t));
    return t;
  }
};

} // namespace dustagg
