// soilbag-critical-timestep: the critical time step of velocity Verlet for a
// 2D disk scene given as a list of particles and springs, by the package's
// shared estimate (src_fix/core/timestep.h: block Gershgorin rows per body).
//
// Used by the accuracy study (postproc/soilbag/studies/accuracy.py) to express time steps
// as fractions of the critical one before a scene-wide time-step style exists.
//
// Input (a file or stdin), one record per line, '#' comments:
//   particle ID m I                       mass and moment of inertia
//   contact ID_i ID_j kn kt beta l_i l_j  pair contact: normal and tangential
//                                         stiffness, damping ratio, lever arms
//   wall ID kn kt beta l                  contact with a fixed wall
//   bond ID_i ID_j kn ks kb l_i l_j       parallel bond: normal and shear
//                                         stiffness (kbar A), bending (kbar I),
//                                         lever arms to the bond centre
// Every spring acts on the translation (block x, y of mass m) and, through its
// tangential part at lever l, on the rotation (inertia I).  A block row gets
// |K_ij| / sqrt(m_i m_j) per block of the stiffness matrix (timestep.h), with
//   contact  translation-translation max(kn, kt), translation-rotation kt l,
//            rotation-rotation kt l_i l_j   (bond: ks for kt, plus kb on the rotations)
// The damping ratio of a row is the largest of its springs' (a bound: the
// limit falls with beta).
// Output: one line "dt_crit <s> <what>" naming the body and block that set it.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "timestep.h"

namespace {

using soilbag::core::DofRow;

struct Body {
  double m, inertia;
  DofRow trans, rot;
  double beta = 0.0;
  Body(double m_, double i_) : m(m_), inertia(i_), trans(m_), rot(i_) {}
};

[[noreturn]] void die(const std::string &msg) {
  std::cerr << "soilbag-critical-timestep: " << msg << "\n";
  std::exit(1);
}

// Both ends of a spring with translation block norm kn_t, tangential part kt at
// levers li, lj, and rotational coupling kb (bonds): adds the blocks of each end.
void add_link(Body &a, Body *b, double k_trans, double kt, double li, double lj, double kb, double beta) {
  const double mb = b ? b->m : soilbag::core::kInfiniteMass;
  const double ib = b ? b->inertia : soilbag::core::kInfiniteMass;
  // rows of a
  a.trans.add_block(k_trans, a.m);
  a.trans.add_block(k_trans, mb);
  a.trans.add_block(kt * li, a.inertia);
  a.trans.add_block(kt * lj, ib);
  a.rot.add_block(kt * li * li + kb, a.inertia);
  a.rot.add_block(kt * li * lj + kb, ib);
  a.rot.add_block(kt * li, a.m);
  a.rot.add_block(kt * li, mb);
  a.beta = std::max(a.beta, beta);
  if (!b) return;
  b->trans.add_block(k_trans, b->m);
  b->trans.add_block(k_trans, a.m);
  b->trans.add_block(kt * lj, b->inertia);
  b->trans.add_block(kt * li, a.inertia);
  b->rot.add_block(kt * lj * lj + kb, b->inertia);
  b->rot.add_block(kt * li * lj + kb, a.inertia);
  b->rot.add_block(kt * lj, b->m);
  b->rot.add_block(kt * lj, a.m);
  b->beta = std::max(b->beta, beta);
}

}  // namespace

int main(int argc, char **argv) {
  std::ifstream file;
  if (argc > 2) die("usage: soilbag-critical-timestep [scene file]  (stdin without a file)");
  if (argc == 2) {
    file.open(argv[1]);
    if (!file) die(std::string("cannot open '") + argv[1] + "'");
  }
  std::istream &in = argc == 2 ? file : std::cin;
  std::map<long, Body> bodies;
  auto body = [&](long id, int line) -> Body & {
    auto it = bodies.find(id);
    if (it == bodies.end()) die("line " + std::to_string(line) + ": particle " + std::to_string(id) + " not defined");
    return it->second;
  };
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    const auto hash = text.find('#');
    if (hash != std::string::npos) text.erase(hash);
    std::istringstream s(text);
    std::string kind;
    if (!(s >> kind)) continue;
    if (kind == "particle") {
      long id;
      double m, inertia;
      if (!(s >> id >> m >> inertia) || !(m > 0.0) || !(inertia > 0.0))
        die("line " + std::to_string(line) + ": expected 'particle ID m I' with m, I > 0");
      bodies.emplace(id, Body(m, inertia));
    } else if (kind == "contact" || kind == "bond") {
      long i, j;
      double kn, kt, c, li, lj;
      if (!(s >> i >> j >> kn >> kt >> c >> li >> lj))
        die("line " + std::to_string(line) + ": expected '" + kind + " ID_i ID_j kn kt " +
            (kind == "bond" ? "kb" : "beta") + " l_i l_j'");
      Body &a = body(i, line);
      Body &b = body(j, line);
      if (kind == "contact") add_link(a, &b, std::max(kn, kt), kt, li, lj, 0.0, c);
      else add_link(a, &b, std::max(kn, kt), kt, li, lj, c, 0.0);
    } else if (kind == "wall") {
      long i;
      double kn, kt, beta, l;
      if (!(s >> i >> kn >> kt >> beta >> l)) die("line " + std::to_string(line) + ": expected 'wall ID kn kt beta l'");
      add_link(body(i, line), nullptr, std::max(kn, kt), kt, l, 0.0, 0.0, beta);
    } else {
      die("line " + std::to_string(line) + ": unknown record '" + kind + "'");
    }
  }
  if (bodies.empty()) die("no particles");
  soilbag::core::TimestepLimit limit;
  for (const auto &kv : bodies) {
    const Body &b = kv.second;
    limit.consider(soilbag::core::verlet_limit(b.trans.omega2_bound(), b.beta),
                   "translation of particle " + std::to_string(kv.first));
    limit.consider(soilbag::core::verlet_limit(b.rot.omega2_bound(), b.beta),
                   "rotation of particle " + std::to_string(kv.first));
  }
  std::printf("dt_crit %.9g %s\n", limit.dt, limit.what.c_str());
  return 0;
}
