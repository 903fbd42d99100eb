// Love-Weber average stress of a measurement domain, engine-free.
//
//     sigma_ij = (1/V) sum_c d_i^c f_j^c            (paper Eq. 17)
//
// d^c = x_A - x_B is the branch vector of interaction c between body A and body
// B, f^c the force on A from B.  With this order a compressive contact gives a
// positive d.f: the soil-mechanics sign (compression positive) comes out without
// a minus.  For a wall, B is the contact point itself (d = x_A - x_contact); for a
// bond, the bond force between its two particles.  Which interactions of a
// domain count is a rule (StraddleRule); the sums of one domain live in
// StressSums, which a rank fills with what it sees and which MPI adds up
// element-wise.  normalise() turns the sums of one sample into stresses,
// averages of samples are plain means (Window), and derive() computes the
// principal values, p, q, coordination number and fabric from a (mean) sample.
//
// PFC's particle-based measurement-circle formula (rule kParticle):
//     sigma = -(1-n)/sum_p V_p  sum_p sum_c |x^c - x^p| n^{c,p} (x) F^{c,p}
// over the particles p whose centre is inside, n^{c,p} the unit vector from the
// centre of p to contact c, F^{c,p} the force on p, n the porosity of the domain.
// Per interaction that is [A inside] (x_A - x_c) (x) f + [B inside] (x_c - x_B) (x) f,
// which sums to d (x) f when both are inside.
//
// Rule kParticleHalves ("particles"): the same half-branches with the plain 1/V,
// and (in the fix) over every contact of a particle of the group, also those with
// particles outside the group.  A domain that holds all of a body's particles then
// gives its exact Love-Weber volume average: soil-soil contacts d (x) f, contacts with
// the surroundings (bag, walls) the half-branch from the soil centre to the contact
// point; in static equilibrium that is (1/V) sum over the boundary contacts of
// -x_c (x) f_c (f on the body, compression positive).
#ifndef SOILBAG_CORE_LOVE_WEBER_H
#define SOILBAG_CORE_LOVE_WEBER_H

#include <string>
#include <vector>

namespace soilbag {
namespace core {

/// Which interactions of a domain enter its stress (and fabric, contact count).
enum class StraddleRule {
  kContactPoint,  ///< the contact point (bond: its centre) is inside (default)
  kBothCentres,   ///< both centres are inside (wall: centre and contact point)
  kParticle,      ///< PFC: the half-branch of every particle whose centre is inside, porosity-corrected
  kParticleHalves,  ///< the half-branch of every particle whose centre is inside, plain 1/V
};

/// What an interaction is (mirrors soilbag::InteractionKind; the core has no engine headers).
enum class InteractionType { kContact, kWallContact, kBond };

/// Which points of one interaction lie in the domain.
struct Membership {
  bool a = false;  ///< centre of A
  bool b = false;  ///< centre of B (wall: the contact point, which is x_B)
  bool c = false;  ///< contact point (bond: the point where its force acts)
};

/// Raw sums of one domain.  Plain doubles, so MPI can add them element-wise.
struct StressSums {
  enum Index {
    kS = 0,                 ///< 9 values: sum w d_i f_j, row-major (i = 0..2, j = 0..2)
    kFabric = 9,            ///< 6 values: sum w n_i n_j as xx yy zz xy xz yz
    kFabricWeight = 15,     ///< sum w over the contacts in the fabric
    kContacts = 16,         ///< contacts (particle and wall) counted by the rule
    kBonds = 17,            ///< bonds counted by the rule
    kContactEnds = 18,      ///< contact ends at particles whose centre is inside
    kParticles = 19,        ///< particles whose centre is inside
    kParticleVolume = 20,   ///< their full volume (PFC's sum V_p)
    kSolidVolume = 21,      ///< volume of all particles inside the domain (cut at its boundary)
    kSize = 22
  };
  double v[kSize] = {};
  void clear();
  void add(const StressSums &other);
};

/// Adds one interaction.  f: force on A from B; for a wall xb is the contact point
/// (then xc = xb).  Contacts enter the stress, the fabric (normal n = unit(xa - xb))
/// and the counts; bonds only the stress and the bond count.  Coordination counts
/// (contact ends at centres inside) do not depend on the rule.
void add_interaction(StressSums &s, StraddleRule rule, InteractionType type, const Membership &in,
                     const double xa[3], const double xb[3], const double xc[3], const double f[3]);

/// Adds one particle of the group: its full volume, the part of it inside the
/// domain and whether its centre is inside.
void add_particle(StressSums &s, double volume, double volume_inside, bool centre_inside);

/// One sample of one domain, normalised: everything here is linear in what it
/// averages, so a window average is the mean of its samples.
struct Sample {
  double sigma[9] = {};     ///< full tensor (1/V) sum d_i f_j, row-major [Pa]
  double fabric[6] = {};    ///< mean n_i n_j of the counted contacts: xx yy zz xy xz yz
  double contacts = 0.0;
  double bonds = 0.0;
  double particles = 0.0;
  double coordination = 0.0;
  double solid_fraction = 0.0;
  double volume = 0.0;      ///< V [m^3] (area x 1 m in 2D)
};

/// Stress of the sums with domain volume V (> 0).  Rule kParticle replaces 1/V by
/// (1-n)/sum V_p with 1-n = solid volume / V (zero when no centre is inside);
/// kParticleHalves keeps 1/V.
Sample normalise(const StressSums &s, double volume, StraddleRule rule);

/// Running mean of samples.
class Window {
 public:
  void add(const Sample &s);
  int count() const { return count_; }
  Sample mean() const;
  void clear();

 private:
  Sample sum_;
  int count_ = 0;
};

/// Eigenvalues (descending) and unit eigenvectors (rows) of a symmetric 3x3
/// matrix given as xx yy zz xy xz yz (cyclic Jacobi; exact to round-off).
/// Each vector's largest-magnitude component is made positive.
void eigen_symmetric3(const double a[6], double values[3], double vectors[3][3]);

/// Principal values s1 >= s2 of a symmetric 2x2 matrix and the angle (radians,
/// in (-pi/2, pi/2]) of the s1 axis from the x axis; 0 for an isotropic matrix.
void eigen_symmetric2(double xx, double yy, double xy, double &s1, double &s2, double &angle);

/// Output columns: names and units, per dimension (2 or 3).  The order is the
/// order of derive()'s values and of the doc page's table.
struct Column {
  const char *name;
  const char *unit;
  const char *meaning;
};
const std::vector<Column> &columns(int dimension);

/// Computes every output column of a (mean) sample, in columns() order.
/// Compression positive.  2D: p = (s1 + s3)/2, q = (s1 - s3)/2 (Mohr circle, so
/// q/p = sin of the mobilised friction angle); 3D: p = (s1+s2+s3)/3,
/// q = sqrt(3 J2) (von Mises).
void derive(const Sample &s, int dimension, double *out);

}  // namespace core
}  // namespace soilbag

#endif
