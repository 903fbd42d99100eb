// The package's restart record header (src_fix/core/restart_record.h): a sound
// record reads back exactly; every single-byte change, every truncation, another
// style, another version and the headerless format of older versions are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "restart_record.h"

using namespace soilbag::core;

namespace {

std::vector<double> payload() { return {1.5, -2.25, 0.0, 1e-300, 3.0e8, 42.0}; }

std::vector<char> bytes_of(const std::vector<double> &v) {
  std::vector<char> b(v.size() * sizeof(double));
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

}  // namespace

TEST(RestartRecord, RoundTripIsExact) {
  const std::vector<char> b = bytes_of(pack_record(RecordStyle::kBagChain, 1, payload()));
  std::vector<double> out;
  EXPECT_EQ(unpack_record(b.data(), b.size(), RecordStyle::kBagChain, 1, out), "");
  EXPECT_EQ(out, payload());
}

TEST(RestartRecord, EmptyPayload) {
  const std::vector<char> b = bytes_of(pack_record(RecordStyle::kWallServo, 3, {}));
  std::vector<double> out{1.0};
  EXPECT_EQ(unpack_record(b.data(), b.size(), RecordStyle::kWallServo, 3, out), "");
  EXPECT_TRUE(out.empty());
}

TEST(RestartRecord, TrailingBytesAreIgnored) {
  // the engine's buffer may be larger than the record (allocation rounding)
  std::vector<char> b = bytes_of(pack_record(RecordStyle::kDampingCundall, 1, payload()));
  b.resize(b.size() + 13, '\x7f');
  std::vector<double> out;
  EXPECT_EQ(unpack_record(b.data(), b.size(), RecordStyle::kDampingCundall, 1, out), "");
  EXPECT_EQ(out, payload());
}

TEST(RestartRecord, EveryChangedByteIsDetected) {
  const std::vector<char> good = bytes_of(pack_record(RecordStyle::kBagChain, 1, payload()));
  for (size_t k = 0; k < good.size(); ++k) {
    for (unsigned char flip : {0x01u, 0x80u, 0xffu}) {
      std::vector<char> b = good;
      b[k] = static_cast<char>(b[k] ^ flip);
      std::vector<double> out;
      EXPECT_NE(unpack_record(b.data(), b.size(), RecordStyle::kBagChain, 1, out), "") << "byte " << k;
      EXPECT_TRUE(out.empty());
    }
  }
}

TEST(RestartRecord, EveryTruncationIsDetected) {
  const std::vector<char> good = bytes_of(pack_record(RecordStyle::kEnergyBalance, 1, payload()));
  for (size_t n = 0; n < good.size(); ++n) {
    std::vector<double> out;
    EXPECT_NE(unpack_record(good.data(), n, RecordStyle::kEnergyBalance, 1, out), "") << n << " bytes";
  }
}

TEST(RestartRecord, MessagesSayWhatIsWrong) {
  const std::vector<char> b = bytes_of(pack_record(RecordStyle::kBagChain, 1, payload()));
  std::vector<double> out;
  EXPECT_EQ(unpack_record(b.data(), b.size(), RecordStyle::kWallServo, 1, out),
            "is a record of style bag/chain, not wall/servo (damaged)");
  EXPECT_EQ(unpack_record(b.data(), b.size(), RecordStyle::kBagChain, 2, out),
            "is in format version 1; this build reads version 2");
  EXPECT_EQ(unpack_record(b.data(), 8 * 7, RecordStyle::kBagChain, 1, out),
            "declares 6 values but holds 2 (truncated or damaged)");
  EXPECT_EQ(unpack_record(b.data(), 16, RecordStyle::kBagChain, 1, out),
            "holds 16 bytes, too few for the package's record header (truncated, or written by an older version of "
            "the package)");
  // the format of earlier versions: the payload alone
  const std::vector<char> old = bytes_of({1.0, 2.0, 0.5, 3.0, 4.0, 0.5});
  EXPECT_EQ(unpack_record(old.data(), old.size(), RecordStyle::kBagChain, 1, out),
            "does not start with the package's record header (written by an older version of the package, or "
            "damaged)");
  std::vector<char> bad = b;
  bad[8 * 5] ^= 0x10;
  EXPECT_EQ(unpack_record(bad.data(), bad.size(), RecordStyle::kBagChain, 1, out),
            "is damaged: its checksum does not match its values");
}

TEST(RestartRecord, PeratomTagsDifferByStyleAndVersion) {
  EXPECT_NE(peratom_tag(RecordStyle::kWallServo, 1), peratom_tag(RecordStyle::kBagChain, 1));
  EXPECT_NE(peratom_tag(RecordStyle::kWallServo, 1), peratom_tag(RecordStyle::kWallServo, 2));
  EXPECT_EQ(peratom_tag(RecordStyle::kWallServo, 1), kRecordMagic + 129.0);
}

TEST(RestartRecord, PeratomChecksumCoversValuesAndAtom) {
  const std::vector<double> v = {1.0, 0.0, -3.5};
  const double sum = peratom_checksum(v.data(), 3, 17);
  EXPECT_EQ(sum, peratom_checksum(v.data(), 3, 17));
  EXPECT_NE(sum, peratom_checksum(v.data(), 3, 18));  // the record of another atom
  EXPECT_NE(sum, peratom_checksum(v.data(), 2, 17));  // cut short
  std::vector<double> w = v;
  w[2] = -3.5000000000000004;
  EXPECT_NE(sum, peratom_checksum(w.data(), 3, 17));
  EXPECT_EQ(sum, std::floor(sum));                     // an integer, exact as a double
}

// Per-atom records in the engine's layout: sealed records are found by their
// offset in a row and judged sound; a changed value, length, style or atom is not.
TEST(RestartRecord, PeratomSealOffsetAndSoundness) {
  std::vector<double> row(32, 0.0);
  // first record: 2 body values of wall/servo; second: 4 of bag/chain
  row[2] = 1.5, row[3] = -2.5;
  const int n1 = peratom_seal(row.data(), 2, RecordStyle::kWallServo, 1, 7);
  EXPECT_EQ(n1, 5);
  for (int k = 0; k < 4; ++k) row[n1 + 2 + k] = 0.25 * k;
  const int n2 = peratom_seal(row.data() + n1, 4, RecordStyle::kBagChain, 1, 7);
  EXPECT_EQ(n2, 7);
  const int store = n1 + n2;
  EXPECT_EQ(peratom_offset(row.data(), store, 0), 0);
  EXPECT_EQ(peratom_offset(row.data(), store, 1), n1);
  const double *r = row.data() + n1;
  EXPECT_TRUE(peratom_sound(r, store - n1, RecordStyle::kBagChain, 1, 4, 7));
  EXPECT_FALSE(peratom_sound(r, store - n1, RecordStyle::kBagChain, 1, 4, 8));      // another atom
  EXPECT_FALSE(peratom_sound(r, store - n1, RecordStyle::kWallServo, 1, 4, 7));     // another style
  EXPECT_FALSE(peratom_sound(r, store - n1, RecordStyle::kBagChain, 2, 4, 7));      // another version
  EXPECT_FALSE(peratom_sound(r, store - n1, RecordStyle::kBagChain, 1, 3, 7));      // another length
  EXPECT_FALSE(peratom_sound(r, store - n1 - 1, RecordStyle::kBagChain, 1, 4, 7));  // cut short
  EXPECT_FALSE(peratom_sound(nullptr, store, RecordStyle::kBagChain, 1, 4, 7));
  row[n1 + 3] += 1e-12;                                                            // a changed value
  EXPECT_FALSE(peratom_sound(r, store - n1, RecordStyle::kBagChain, 1, 4, 7));
  row[0] = -1.0;                                                                   // a damaged length before it
  EXPECT_EQ(peratom_offset(row.data(), store, 1), store);
}
