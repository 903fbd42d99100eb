#include "restart_record.h"

#include <cmath>
#include <cstring>

namespace soilbag {
namespace core {

const char *record_style_name(int style) {
  switch (style) {
    case static_cast<int>(RecordStyle::kDampingCundall): return "damping/cundall";
    case static_cast<int>(RecordStyle::kWallServo): return "wall/servo";
    case static_cast<int>(RecordStyle::kBagChain): return "bag/chain";
    case static_cast<int>(RecordStyle::kEnergyBalance): return "energy/balance";
    case static_cast<int>(RecordStyle::kBagChainSegments): return "bag/chain/segments";
    default: return "?";
  }
}

std::uint32_t record_checksum(const double *v, std::size_t n) {
  const unsigned char *p = reinterpret_cast<const unsigned char *>(v);
  std::uint32_t h = 2166136261u;
  for (std::size_t k = 0; k < n * sizeof(double); ++k) {
    h ^= p[k];
    h *= 16777619u;
  }
  return h;
}

std::vector<double> pack_record(RecordStyle style, int version, const std::vector<double> &payload) {
  std::vector<double> out;
  out.reserve(kRecordHeader + payload.size());
  out.push_back(kRecordMagic);
  out.push_back(static_cast<double>(style));
  out.push_back(static_cast<double>(version));
  out.push_back(static_cast<double>(payload.size()));
  out.push_back(static_cast<double>(record_checksum(payload.data(), payload.size())));
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

namespace {
bool is_count(double v) { return std::isfinite(v) && v >= 0.0 && v == std::floor(v) && v < 1e15; }
}  // namespace

std::string unpack_record(const void *buf, std::size_t bytes, RecordStyle style, int version,
                          std::vector<double> &payload) {
  payload.clear();
  const std::size_t have = bytes / sizeof(double);
  if (have < static_cast<std::size_t>(kRecordHeader))
    return "holds " + std::to_string(bytes) + " bytes, too few for the package's record header (truncated, or "
           "written by an older version of the package)";
  double h[kRecordHeader];
  std::memcpy(h, buf, sizeof h);
  if (h[0] != kRecordMagic)
    return "does not start with the package's record header (written by an older version of the package, or "
           "damaged)";
  if (h[1] != static_cast<double>(style)) {
    const int other = is_count(h[1]) && h[1] < 100 ? static_cast<int>(h[1]) : 0;
    return std::string("is a record of style ") + record_style_name(other) + ", not " +
           record_style_name(static_cast<int>(style)) + " (damaged)";
  }
  if (h[2] != static_cast<double>(version)) {
    std::string v = is_count(h[2]) ? std::to_string(static_cast<long long>(h[2])) : std::string("?");
    return "is in format version " + v + "; this build reads version " + std::to_string(version);
  }
  if (!is_count(h[3]) || static_cast<std::size_t>(h[3]) > have - kRecordHeader)
    return "declares " + (is_count(h[3]) ? std::to_string(static_cast<long long>(h[3])) : std::string("an invalid number of")) +
           " values but holds " + std::to_string(have - kRecordHeader) + " (truncated or damaged)";
  const std::size_t n = static_cast<std::size_t>(h[3]);
  payload.resize(n);
  if (n) std::memcpy(payload.data(), static_cast<const char *>(buf) + sizeof h, n * sizeof(double));
  if (static_cast<double>(record_checksum(payload.data(), n)) != h[4]) {
    payload.clear();
    return "is damaged: its checksum does not match its values";
  }
  return "";
}

double peratom_tag(RecordStyle style, int version) {
  return kRecordMagic + 64.0 * static_cast<double>(style) + static_cast<double>(version);
}

double peratom_checksum(const double *v, int n, long atom_id) {
  std::uint32_t h = record_checksum(v, static_cast<std::size_t>(n));
  const unsigned char *p = reinterpret_cast<const unsigned char *>(&atom_id);
  for (std::size_t k = 0; k < sizeof atom_id; ++k) {
    h ^= p[k];
    h *= 16777619u;
  }
  return static_cast<double>(h);
}

int peratom_seal(double *buf, int n, RecordStyle style, int version, long atom_id) {
  buf[0] = n + 3;
  buf[1] = peratom_tag(style, version);
  buf[n + 2] = peratom_checksum(buf + 2, n, atom_id);
  return n + 3;
}

int peratom_offset(const double *row, int store, int nth) {
  int m = 0;
  for (int k = 0; k < nth; ++k) {
    const double len = m < store ? row[m] : -1.0;
    if (!(len >= 1.0 && len <= store)) return store;
    m += static_cast<int>(len);
  }
  return m;
}

bool peratom_sound(const double *r, int room, RecordStyle style, int version, int n, long atom_id) {
  return r && n >= 0 && room >= n + 3 && r[0] == n + 3.0 && r[1] == peratom_tag(style, version) &&
         r[n + 2] == peratom_checksum(r + 2, n, atom_id);
}

}  // namespace core
}  // namespace soilbag
