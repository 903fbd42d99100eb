// The package's restart records, engine-free: a header that says whose record
// it is, in which format version, how long it is and what it held (a checksum),
// so that a record read back from a damaged or truncated file, from an older
// version of the package or from another style is recognised as such instead of
// being used.
//
// Global record (Fix::write_restart / Fix::restart), all doubles:
//   magic, style, version, count, checksum, payload[count]
// magic is the bytes of "soil" read as an integer, style one of RecordStyle,
// checksum the 32-bit FNV-1a hash of the payload's bytes.
// Per-atom record (pack_restart / unpack_restart): the engine's leading length,
// then peratom_tag(style, version), the style's values, and their checksum
// with the atom's ID (peratom_checksum), so that a record cut short (the engine
// then reads stale buffer values) or given to another atom is recognised.
#ifndef SOILBAG_CORE_RESTART_RECORD_H
#define SOILBAG_CORE_RESTART_RECORD_H

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace soilbag {
namespace core {

enum class RecordStyle { kDampingCundall = 1, kWallServo = 2, kBagChain = 3, kEnergyBalance = 4, kBagChainSegments = 5 };

constexpr double kRecordMagic = 1936681324.0;  // 's' 'o' 'i' 'l' as a 32-bit integer
constexpr int kRecordHeader = 5;               // doubles before the payload

/// Name of a style code ("bag/chain"), "?" for an unknown one.
const char *record_style_name(int style);

/// 32-bit FNV-1a hash of the bytes of n doubles.
std::uint32_t record_checksum(const double *v, std::size_t n);

/// Header + payload of a global record.
std::vector<double> pack_record(RecordStyle style, int version, const std::vector<double> &payload);

/// Checks a global record of at most `bytes` bytes at `buf` (any alignment) and
/// copies its payload.  Returns "" if it is a sound record of `style` in
/// `version`, else what is wrong, as the end of a sentence that begins with
/// "the restart file's record ..." ("is damaged: its checksum does not match").
std::string unpack_record(const void *buf, std::size_t bytes, RecordStyle style, int version,
                          std::vector<double> &payload);

/// Second value of every per-atom record of `style` in `version`.
double peratom_tag(RecordStyle style, int version);

/// Last value of a per-atom record: 32-bit FNV-1a hash of its n values and the atom ID.
double peratom_checksum(const double *v, int n, long atom_id);

// A per-atom record is [length = n + 3, tag, body (n values), checksum], in a
// row of the engine's per-atom restart store where every record starts with
// its length.

/// Writes length, tag and checksum around the n body values already at
/// buf + 2; returns the record's length.
int peratom_seal(double *buf, int n, RecordStyle style, int version, long atom_id);

/// Offset of the nth record (0-based) in a row of `store` values; `store` if
/// the lengths before it are damaged (then no record fits there).
int peratom_offset(const double *row, int store, int nth);

/// Whether the `room` values at r hold a sound record of `style` in `version`
/// for atom `atom_id` with an n-value body (length, tag and checksum agree).
bool peratom_sound(const double *r, int room, RecordStyle style, int version, int n, long atom_id);

}  // namespace core
}  // namespace soilbag

#endif
