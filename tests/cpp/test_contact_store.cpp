// Kernel tests of the per-atom contact store (kernels/contact_store.h): add/find/remove, the
// sweep of unseen records, pack/unpack round trips of both ID codecs (every record field,
// exchange and restart), the capacity limit and the local-contact listing; the wall's per-atom
// rows (kernels/wall_contacts.h) through the same paths.
#include "contact_store.h"
#include "wall_contacts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

using namespace dustagg;

namespace {
void fill(double *rec, double base)
{
  for (int k = 0; k < Record::SIZE; ++k) rec[k] = base + k;
}
} // namespace

TEST(ContactStore, AddFindRemove)
{
  ContactStore st(4, IdCodec::BITS);
  st.grow(3);
  EXPECT_EQ(st.count(0), 0);
  EXPECT_EQ(st.find(0, 7), -1);
  const int s7 = st.add(0, 7), s9 = st.add(0, 9), s11 = st.add(0, 11);
  EXPECT_EQ(s7, 0);
  EXPECT_EQ(s9, 1);
  EXPECT_EQ(s11, 2);
  fill(st.record(0, s7), 70);
  fill(st.record(0, s9), 90);
  fill(st.record(0, s11), 110);
  EXPECT_EQ(st.count(0), 3);
  EXPECT_EQ(st.find(0, 9), 1);
  EXPECT_EQ(st.find(1, 9), -1); // per atom
  st.remove(0, 0);              // the last slot moves in
  EXPECT_EQ(st.count(0), 2);
  EXPECT_EQ(st.find(0, 7), -1);
  EXPECT_EQ(st.find(0, 11), 0);
  EXPECT_EQ(st.record(0, 0)[0], 110.0);
  EXPECT_EQ(st.partner_of(0, 1), 9);
  st.copy(0, 2);
  EXPECT_EQ(st.count(2), 2);
  EXPECT_EQ(st.record(2, 1)[Record::SIZE - 1], 90.0 + Record::SIZE - 1);
  st.set(2);
  EXPECT_EQ(st.count(2), 0);
}

TEST(ContactStore, CapacityIsReported)
{
  ContactStore st(2, IdCodec::BITS);
  st.grow(1);
  EXPECT_EQ(st.add(0, 1), 0);
  EXPECT_EQ(st.add(0, 2), 1);
  EXPECT_EQ(st.add(0, 3), -1); // full: the host raises its error
  EXPECT_EQ(st.count(0), 2);
  // an incoming atom with more contacts than the capacity is refused, the atom unchanged
  ContactStore big(3, IdCodec::BITS);
  big.grow(1);
  for (int t = 1; t <= 3; ++t) big.add(0, t);
  std::vector<double> buf(big.maxsize_packed());
  big.pack(0, buf.data());
  EXPECT_EQ(st.unpack(0, buf.data()), -1);
  EXPECT_EQ(st.count(0), 2);
}

TEST(ContactStore, SweepBooksUnseenAsBroken)
{
  ContactStore st(4, IdCodec::BITS);
  st.grow(2);
  for (int t = 1; t <= 3; ++t) {
    const int s = st.add(0, 10 + t);
    double *r = st.record(0, s);
    fill(r, 0);
    r[Record::U] = 1.0 * t;
    r[Record::UT] = 0.1 * t;
    r[Record::UT + 1] = 0.01 * t;
    r[Record::UT + 2] = 0.001 * t;
  }
  st.begin_step(2);
  st.mark(0, st.find(0, 12)); // only the contact with 12 is met this step
  st.sweep_unseen(2);
  EXPECT_EQ(st.count(0), 1);
  EXPECT_EQ(st.partner_of(0, 0), 12);
  // half of each removed contact's energy (1 + 3), per channel
  EXPECT_DOUBLE_EQ(st.dissipated[Energy::D_BREAK], 0.5 * 4.0);
  EXPECT_DOUBLE_EQ(st.dissipated[Energy::D_ROLL], 0.5 * 0.4);
  EXPECT_DOUBLE_EQ(st.dissipated[Energy::D_SLIDE], 0.5 * 0.04);
  EXPECT_DOUBLE_EQ(st.dissipated[Energy::D_TWIST], 0.5 * 0.004);
  // a new slot counts as seen in its step
  st.begin_step(2);
  st.add(0, 99);
  st.sweep_unseen(2);
  EXPECT_EQ(st.count(0), 1);
  EXPECT_EQ(st.partner_of(0, 0), 99);
}

// sweep_unseen() skips its pass only when every slot of the local atoms was met: marks counted
// once however often a slot is marked, a removed seen slot uncounted, ghosts' slots ignored
TEST(ContactStore, SweepCountsMarkedSlots)
{
  ContactStore st(4, IdCodec::BITS);
  st.grow(3);
  for (int t = 1; t <= 3; ++t) fill(st.record(0, st.add(0, 10 + t)), 0);
  fill(st.record(1, st.add(1, 20)), 0);
  fill(st.record(2, st.add(2, 30)), 0); // atom 2: a ghost below (nlocal = 2)
  st.begin_step(2);
  for (int t = 1; t <= 3; ++t) st.mark(0, st.find(0, 10 + t));
  st.mark(0, st.find(0, 11)); // twice: still one slot
  st.sweep_unseen(2);         // atom 1's slot was not met
  EXPECT_EQ(st.count(0), 3);
  EXPECT_EQ(st.count(1), 0);
  EXPECT_EQ(st.count(2), 1);
  // all met, one of them removed after its mark (a break): nothing else swept
  st.begin_step(2);
  for (int t = 1; t <= 3; ++t) st.mark(0, st.find(0, 10 + t));
  st.remove(0, st.find(0, 12));
  st.sweep_unseen(2);
  EXPECT_EQ(st.count(0), 2);
  // one slot left unmarked: the pass runs and removes it
  st.begin_step(2);
  st.mark(0, st.find(0, 11));
  st.sweep_unseen(2);
  EXPECT_EQ(st.count(0), 1);
  EXPECT_EQ(st.partner_of(0, 0), 11);
}

// One copy per step (the pair loop's authority, ContactStore's header): a contact of local
// atoms 0 (ID 5) and 1 (ID 9), the authority on atom 0 (lower ID) with peer 1, and a contact of
// atom 1 with a ghost (ID 30, its own authority, no peer). After the step the mirror still
// holds the old record until something reads or moves it: pack(), pack_restart() and copy()
// bring it up to date first, once per step.
namespace {
struct TwoLocal {
  ContactStore st{4, IdCodec::BITS};
  const int64_t tag[3] = {5, 9, 30};
  int a = 0, m = 0; // the authority's and the mirror's slots
  TwoLocal()
  {
    st.grow(3);
    a = st.add(0, 9);
    m = st.add(1, 5);
    fill(st.record(0, a), 1.0);
    fill(st.record(1, m), 1.0);
    fill(st.record(1, st.add(1, 30)), 7.0);
    st.set_peer(0, a, 1);
  }
  void step(double base) // what a step of the pair loop leaves: the authority updated only
  {
    st.begin_step(2);
    fill(st.record(0, a), base);
    st.record(0, a)[Record::U] = base;
    st.add_marks(st.mark_slot(0, a, 2) + st.mark_slot(1, st.find(1, 30)));
    st.sweep_unseen(2, tag);
    st.mirrors_pending(2, tag);
  }
};
} // namespace

TEST(ContactStore, MirrorsBroughtUpToDateBeforeTheyAreRead)
{
  for (int how = 0; how < 3; ++how) {
    TwoLocal t;
    t.step(2.0);
    EXPECT_TRUE(t.st.mirrors_are_pending());
    EXPECT_EQ(t.st.record(1, t.m)[0], 1.0) << "the step wrote the mirror";
    std::vector<double> buf(1 + t.st.maxsize_packed());
    if (how == 0) t.st.pack(1, buf.data());
    if (how == 1) t.st.pack_restart(1, buf.data());
    if (how == 2) t.st.copy(1, 2);
    EXPECT_FALSE(t.st.mirrors_are_pending());
    for (int k = 0; k < Record::SIZE; ++k)
      EXPECT_EQ(t.st.record(1, t.m)[k], t.st.record(0, t.a)[k]) << "field " << k << ", " << how;
    if (how == 0) EXPECT_EQ(buf[2], 2.0); // the packed mirror: the authority's record
    if (how == 2) EXPECT_EQ(t.st.record(2, t.m)[0], 2.0);
    EXPECT_EQ(t.st.record(1, 1)[0], 7.0) << "a slot without peer is its own authority";
    EXPECT_EQ(t.st.sync_mirrors(), 0); // nothing pending: no pass
  }
}

TEST(ContactStore, SweepCountsMirrorsAndBooksCurrentCopies)
{
  // met: the authority stands for its mirror, nothing is swept
  TwoLocal t;
  t.step(2.0);
  EXPECT_EQ(t.st.count(0), 1);
  EXPECT_EQ(t.st.count(1), 2);
  // not met (the pair beyond reach): both copies swept, each booking half of the authority's
  // record of the last step (the stale mirror would give 0.5 (U_old + U))
  t.st.begin_step(2);
  t.st.add_marks(t.st.mark_slot(1, t.st.find(1, 30)));
  EXPECT_EQ(t.st.sweep_unseen(2, t.tag), 0);
  EXPECT_EQ(t.st.count(0), 0);
  EXPECT_EQ(t.st.count(1), 1);
  EXPECT_EQ(t.st.dissipated[Energy::D_BREAK], 2.0);
  // an authority met whose mirror is missing: reported with both IDs
  TwoLocal u;
  u.st.remove(1, u.m);
  u.st.begin_step(2);
  u.st.add_marks(u.st.mark_slot(0, u.a, 2) + u.st.mark_slot(1, u.st.find(1, 30)));
  int64_t ids[2] = {0, 0};
  EXPECT_EQ(u.st.sweep_unseen(2, u.tag, ids), 1);
  EXPECT_EQ(ids[0], 5);
  EXPECT_EQ(ids[1], 9);
}

TEST(ContactStore, PackUnpackRoundTrip)
{
  for (IdCodec codec : {IdCodec::BITS, IdCodec::VALUE}) {
    ContactStore a(3, codec), b(3, codec);
    a.grow(1);
    b.grow(2);
    const int64_t ids[2] = {5, codec == IdCodec::BITS ? (int64_t(1) << 40) + 3 : 123456};
    for (int k = 0; k < 2; ++k) fill(a.record(0, a.add(0, ids[k])), 100.0 * k + 0.25);
    std::vector<double> buf(a.maxsize_packed() + 1);
    const int m = a.pack(0, buf.data());
    EXPECT_EQ(m, a.size_packed(0));
    EXPECT_EQ(m, 1 + 2 * (1 + Record::SIZE));
    EXPECT_EQ(buf[0], 2.0);
    if (codec == IdCodec::VALUE) EXPECT_EQ(buf[1], 5.0); // LIGGGHTS: the value itself
    EXPECT_EQ(b.unpack(1, buf.data()), m);
    ASSERT_EQ(b.count(1), 2);
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(b.partner_of(1, k), ids[k]);
      for (int c = 0; c < Record::SIZE; ++c) EXPECT_EQ(b.record(1, k)[c], a.record(0, k)[c]);
    }
    // restart entry: [own length, packed atom], found after earlier fixes' entries
    std::vector<double> extra(3 + 1 + a.maxsize_packed());
    extra[0] = 3.0; // an earlier fix's entry of 3 values
    const int mr = a.pack_restart(0, &extra[3]);
    EXPECT_EQ(mr, 1 + m);
    EXPECT_EQ(extra[3], double(mr));
    b.set(0);
    EXPECT_EQ(b.unpack_restart(0, extra.data(), 1), m);
    EXPECT_EQ(b.partner_of(0, 1), ids[1]);
  }
}

TEST(ContactStore, GrowKeepsContents)
{
  ContactStore st(2, IdCodec::BITS);
  st.grow(1);
  fill(st.record(0, st.add(0, 4)), 3.0);
  st.grow(1000);
  EXPECT_EQ(st.count(0), 1);
  EXPECT_EQ(st.count(999), 0);
  EXPECT_EQ(st.partner_of(0, 0), 4);
  EXPECT_EQ(st.record(0, 0)[2], 5.0);
}

TEST(ContactStore, LocalListingOncePerContact)
{
  ContactStore st(4, IdCodec::BITS);
  st.grow(3);
  const int tag[3] = {1, 2, 3};
  const int mask[3] = {1, 1, 0};
  // contact 1-2 on both atoms, 2-3 on both
  st.record(0, st.add(0, 2))[Record::DELTA] = 0.5;
  st.add(1, 1);
  st.record(1, st.add(1, 3))[Record::FN] = -2.0;
  st.add(2, 2);
  ASSERT_EQ(st.count_local(3, tag, mask, 1), 2);
  double rows[2][ContactStore::LOCAL_COLUMNS];
  double *array[2] = {rows[0], rows[1]};
  st.list_local(3, tag, mask, 1, array);
  EXPECT_EQ(rows[0][0], 1.0);
  EXPECT_EQ(rows[0][1], 2.0);
  EXPECT_EQ(rows[0][2], 0.5);
  EXPECT_EQ(rows[1][0], 2.0);
  EXPECT_EQ(rows[1][1], 3.0);
  EXPECT_EQ(rows[1][4], -2.0);
}

namespace {
// a record whose every field holds a value no other field has and no default would give
void named_record(double *r, double salt)
{
  for (int k = 0; k < 3; ++k) {
    r[Record::NI + k] = std::sqrt(2.0) * (k + 1) + salt;  // pointer of i
    r[Record::NJ + k] = -std::sqrt(3.0) * (k + 1) + salt; // pointer of j
    r[Record::UT + k] = 1e-17 * (k + 1.5) + salt;          // springs' energies
  }
  r[Record::PHI] = 0.0123 + salt;   // twisting angle
  r[Record::DELTA] = -4.5e-10 + salt;
  r[Record::A] = 3.25e-8 + salt;
  r[Record::FN] = -7.5e-8 + salt;
  r[Record::U] = 2.5e-16 + salt;
}

void expect_named(const double *got, const double *want, const char *path)
{
  const char *names[Record::SIZE] = {"NI.x", "NI.y", "NI.z", "NJ.x", "NJ.y", "NJ.z", "PHI",
                                     "DELTA", "A", "FN", "U", "UT.roll", "UT.slide", "UT.twist"};
  static_assert(Record::SIZE == 14, "a new record field: name it here and in named_record()");
  for (int k = 0; k < Record::SIZE; ++k)
    EXPECT_EQ(got[k], want[k]) << path << ": field " << names[k];
}
} // namespace

TEST(ContactStore, EveryRecordFieldSurvivesExchangeRestartAndCopy)
{
  for (IdCodec codec : {IdCodec::BITS, IdCodec::VALUE}) {
    ContactStore a(4, codec), b(4, codec);
    a.grow(2);
    b.grow(3);
    const int64_t ids[3] = {7, 8, codec == IdCodec::BITS ? (int64_t(1) << 50) + 1 : 2000000000};
    double want[3][Record::SIZE];
    for (int k = 0; k < 3; ++k) {
      named_record(want[k], 0.001 * k);
      std::memcpy(a.record(0, a.add(0, ids[k])), want[k], sizeof(want[k]));
    }
    // exchange
    std::vector<double> buf(a.maxsize_packed());
    const int m = a.pack(0, buf.data());
    ASSERT_EQ(b.unpack(2, buf.data()), m);
    ASSERT_EQ(b.count(2), 3);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(b.partner_of(2, k), ids[k]);
      expect_named(b.record(2, k), want[k], "exchange");
    }
    // restart, behind another fix's entry of 5 values
    std::vector<double> extra(5 + 1 + a.maxsize_packed(), -1.0);
    extra[0] = 5.0;
    a.pack_restart(0, &extra[5]);
    ASSERT_EQ(b.unpack_restart(0, extra.data(), 1), m);
    ASSERT_EQ(b.count(0), 3);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(b.partner_of(0, k), ids[k]);
      expect_named(b.record(0, k), want[k], "restart");
    }
    // copy (sorting, deleting atoms) and remove (the last slot moves in)
    b.copy(0, 1);
    b.remove(1, 0);
    ASSERT_EQ(b.count(1), 2);
    EXPECT_EQ(b.partner_of(1, 0), ids[2]);
    expect_named(b.record(1, 0), want[2], "copy + remove");
    expect_named(b.record(1, 1), want[1], "copy");
  }
}

TEST(WallContacts, EveryRecordFieldSurvivesExchangeRestartAndCopy)
{
  WallContacts a, b;
  a.grow(2);
  b.grow(3);
  double want[Record::SIZE];
  named_record(want, 0.5);
  std::vector<double> row(WallContacts::ROW);
  row[0] = 1.0; // in contact
  std::memcpy(&row[1], want, sizeof(want));
  a.unpack(1, row.data());
  ASSERT_TRUE(a.has_contact(1));
  EXPECT_FALSE(a.has_contact(0));
  std::vector<double> buf(WallContacts::ROW);
  EXPECT_EQ(a.pack(1, buf.data()), WallContacts::ROW);
  b.unpack(2, buf.data());
  EXPECT_TRUE(b.has_contact(2));
  expect_named(b.record(2), want, "wall exchange");
  std::vector<double> extra(2 + WallContacts::size_restart(), -1.0);
  extra[0] = 2.0; // an earlier fix's entry of 2 values
  EXPECT_EQ(a.pack_restart(1, &extra[2]), WallContacts::size_restart());
  b.unpack_restart(0, extra.data(), 1);
  EXPECT_TRUE(b.has_contact(0));
  expect_named(b.record(0), want, "wall restart");
  b.copy(0, 1);
  expect_named(b.record(1), want, "wall copy");
  b.set(1);
  EXPECT_FALSE(b.has_contact(1));
}
