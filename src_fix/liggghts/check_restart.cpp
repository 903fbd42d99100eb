// check_restart FILE (check_restart.h): rank 0 reads the file and walks it
// (src_fix/core/restart_file.cpp, engine-free); the verdict is broadcast, so
// that every rank stops at the same error->all (no rank left waiting in MPI).
#include "check_restart.h"

#include <mpi.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "comm.h"
#include "error.h"
#include "lammps.h"
#include "lmptype.h"
#include "restart_file.h"

using namespace LAMMPS_NS;

namespace {

std::string summary_line(const std::string &file, const soilbag::core::RestartFileCheck &c,
                         soilbag::core::RestartEngine engine) {
  const soilbag::core::RestartFileSummary &s = c.summary;
  std::string fixes;
  for (const std::string &f : s.fixes) fixes += (fixes.empty() ? "" : ", ") + f.substr(0, f.find(' '));
  std::string styles;
  for (const std::string &st : s.styles) styles += (styles.empty() ? "" : ", ") + st;
  return "check_restart: " + file + ": a complete " + soilbag::core::restart_engine_name(engine) + " restart file (" +
         std::to_string(s.bytes) + " bytes; step " + std::to_string(s.step) + ", " + std::to_string(s.natoms) +
         " atoms in " + std::to_string(s.nprocs) + " chunk(s), atom style " + s.atom_style + ", " +
         (styles.empty() ? std::string("no force field") : styles) + "; fix records: " +
         (fixes.empty() ? std::string("none") : fixes) + ")";
}

}  // namespace

void CheckRestart::command(int narg, char **arg) {
  const soilbag::core::RestartEngine engine =
#if defined(SOILBAG_ENGINE_LAMMPS)
      soilbag::core::RestartEngine::kLammps2021;
#else
      soilbag::core::RestartEngine::kLiggghts38;
#endif
  if (narg != 1)
    soilbag::error_all(lmp, FLERR, "check_restart: expected one argument, the restart file's name (got " +
                                       std::to_string(narg) + ")");
  const std::string file = arg[0];
  if (file.find_first_of("*%") != std::string::npos)
    soilbag::error_all(lmp, FLERR, "check_restart: " + file + ": a '*' or '%' in the name (the latest of several "
                                   "files, per-processor files) is not supported: give the one file read_restart "
                                   "is to read");
  int me = 0;
  MPI_Comm_rank(world, &me);
  std::string verdict;  // empty: complete
  std::string summary;
  if (me == 0) {
    std::vector<unsigned char> data;
    FILE *fp = std::fopen(file.c_str(), "rb");
    if (!fp) {
      verdict = "check_restart: cannot open " + file + " (" + std::strerror(errno) + ")";
    } else {
      unsigned char chunk[1 << 16];
      std::size_t n;
      while ((n = std::fread(chunk, 1, sizeof chunk, fp)) > 0) data.insert(data.end(), chunk, chunk + n);
      if (std::ferror(fp)) verdict = "check_restart: cannot read " + file + " (" + std::strerror(errno) + ")";
      std::fclose(fp);
    }
    if (verdict.empty()) {
      soilbag::core::RestartIntSizes sizes;
      sizes.smallint = sizeof(smallint);
      sizes.tagint = sizeof(tagint);
      sizes.bigint = sizeof(bigint);
#if defined(SOILBAG_ENGINE_LAMMPS)
      sizes.imageint = sizeof(imageint);
#endif
      const soilbag::core::RestartFileCheck c = soilbag::core::check_restart_file(data.data(), data.size(), engine, sizes);
      if (c.ok) {
        summary = summary_line(file, c, engine);
      } else {
        verdict = "check_restart: " + file + " is not a complete " + soilbag::core::restart_engine_name(engine) +
                  " restart file (" + std::to_string(data.size()) + " bytes): at byte " + std::to_string(c.offset) +
                  ": " + c.problem + "; read_restart would not read it safely (docs/check_restart.md)";
      }
    }
  }
  int len = static_cast<int>(verdict.size());
  MPI_Bcast(&len, 1, MPI_INT, 0, world);
  if (len > 0) {
    verdict.resize(static_cast<std::size_t>(len));
    MPI_Bcast(&verdict[0], len, MPI_CHAR, 0, world);
    soilbag::error_all(lmp, FLERR, verdict);
  }
  if (me == 0)
    for (FILE *out : {screen, logfile})
      if (out) std::fprintf(out, "%s\n", summary.c_str());
}
