// The engines' restart file format, walked end to end without the engine
// (command check_restart, docs/check_restart.md): so that a truncated or
// damaged file is reported with the byte offset and what was expected there,
// before the engine's own read_restart, which trusts every length it reads
// (a cut file can crash it or, at 2 ranks and more, hang it).
//
// Both engines write (write_restart.cpp of each):
//   [LAMMPS: magic "LammpS RestartT\0", endian int 1, format revision int]
//   header        flag/value pairs until flag -1 (version string, integer
//                 sizes, units, step, dimension, processor count, boundaries,
//                 atom style, counts, box, ...)
//   groups        count, then up to 32 (length, name) entries
//   type arrays   flag/values until -1 (per-type masses)
//   force fields  (flag, style name, the style's own data) until -1; the
//                 style's data carries no length: its end is found as the one
//                 offset from which the rest of the file reads completely
//   fix records   count of global records (ID, style, length, bytes), count
//                 of per-atom records (ID, style, largest size)
//   [LAMMPS: file layout flags until -1]
//   atom chunks   one per processor that wrote the file: [LAMMPS: flag PERPROC]
//                 count n of doubles, n doubles = atom records, each led by its
//                 own length in doubles
//   [LAMMPS: the magic string again]
//   end of file
// The walk checks every length against the bytes that remain, every count
// against its range, the atoms against the header's atom count, and that the
// file ends exactly where the format ends.  All values are in the byte order
// and integer sizes of the machine and engine that check (a file from another
// byte order is recognised and named as such).
#ifndef SOILBAG_CORE_RESTART_FILE_H
#define SOILBAG_CORE_RESTART_FILE_H

#include <cstddef>
#include <string>
#include <vector>

namespace soilbag {
namespace core {

enum class RestartEngine { kLiggghts38, kLammps2021 };

/// Sizes of the engine's integer types (lmptype.h), which the header records.
struct RestartIntSizes {
  int smallint = 4;
  int tagint = 4;
  int bigint = 8;
  int imageint = 4;  // LAMMPS only
};

/// What a complete file holds.
struct RestartFileSummary {
  std::string version;                     // the header's version string
  std::string atom_style;
  std::string units;
  long long step = -1;
  long long natoms = -1;
  int nprocs = -1;                         // atom chunks (processors that wrote the file)
  int revision = 0;                        // LAMMPS' format revision (0 for LIGGGHTS)
  std::vector<std::string> styles;         // force-field styles ("pair gran")
  std::vector<std::string> fixes;          // global fix records ("bag (bag/chain, 2264 bytes)")
  std::vector<std::string> peratom_fixes;  // per-atom fix records ("bag (bag/chain)")
  long long atoms_read = 0;                // atom records in the chunks
  std::size_t atoms_at = 0;                // offset of the first atom chunk
  std::size_t bytes = 0;
};

struct RestartFileCheck {
  bool ok = false;
  std::size_t offset = 0;  // where the file departs from the format (not ok)
  std::string problem;     // "expected ..., found ..." (not ok)
  RestartFileSummary summary;
};

/// Walks `size` bytes of a restart file of `engine`.
RestartFileCheck check_restart_file(const unsigned char *data, std::size_t size, RestartEngine engine,
                                    const RestartIntSizes &sizes);

/// "LIGGGHTS 3.8" or "LAMMPS 29 Sep 2021".
const char *restart_engine_name(RestartEngine engine);

}  // namespace core
}  // namespace soilbag

#endif
