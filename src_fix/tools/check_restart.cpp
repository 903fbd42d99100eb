// soilbag-check-restart: the walk of the deck command check_restart
// (src_fix/core/restart_file.h, docs/check_restart.md) without an engine, for
// scripts and for many files at once (the tests cut one file at hundreds of
// offsets):
//   soilbag-check-restart --engine liggghts|lammps FILE...
// One line per file: "FILE: ok ..." or "FILE: at byte N: <what was expected>".
// Exit status 0 if every file is complete, 1 if some is not, 2 for bad usage.
// The integer sizes checked are those of Debian's engines (smallint and tagint
// 4 bytes, bigint 8, imageint 4); the deck command uses its engine's own.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "restart_file.h"

using soilbag::core::RestartEngine;

int main(int argc, char **argv) {
  if (argc < 4 || std::strcmp(argv[1], "--engine") != 0 ||
      (std::strcmp(argv[2], "liggghts") != 0 && std::strcmp(argv[2], "lammps") != 0)) {
    std::fprintf(stderr, "usage: soilbag-check-restart --engine liggghts|lammps FILE...\n");
    return 2;
  }
  const RestartEngine engine = !std::strcmp(argv[2], "lammps") ? RestartEngine::kLammps2021 : RestartEngine::kLiggghts38;
  int status = 0;
  for (int k = 3; k < argc; ++k) {
    std::ifstream in(argv[k], std::ios::binary);
    if (!in) {
      std::printf("%s: cannot open (%s)\n", argv[k], std::strerror(errno));
      status = 1;
      continue;
    }
    const std::vector<unsigned char> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const soilbag::core::RestartFileCheck c = soilbag::core::check_restart_file(data.data(), data.size(), engine, {});
    if (c.ok) {
      std::printf("%s: ok, a complete %s restart file (%zu bytes; step %lld, %lld atoms in %d chunk(s))\n", argv[k],
                  soilbag::core::restart_engine_name(engine), data.size(), c.summary.step, c.summary.natoms,
                  c.summary.nprocs);
    } else {
      std::printf("%s: at byte %zu: %s\n", argv[k], c.offset, c.problem.c_str());
      status = 1;
    }
  }
  return status;
}
