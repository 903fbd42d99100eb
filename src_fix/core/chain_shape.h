// Geometry of a chain of particle centres (a bag's outline), engine-free.
//
// The bag is the polygon through the centres of its particles, in chain order.
// Its perimeter is the sum of the centre-to-centre distances (with the closing
// segment for a closed chain), its area the shoelace formula on the centres,
// its width and height the extents of the centres along x and y (the paper's
// B and H are measured on the same centre line: the bag particles sit on the
// stadium outline of Eqs. 8-9).
#ifndef SOILBAG_CORE_CHAIN_SHAPE_H
#define SOILBAG_CORE_CHAIN_SHAPE_H

#include <string>
#include <vector>

namespace soilbag {
namespace core {

struct ChainShape {
  double length = 0.0;                        ///< perimeter through the centres (m)
  double xmin = 0.0, xmax = 0.0, ymin = 0.0, ymax = 0.0;
  double area = 0.0;                          ///< |shoelace area| of the centre polygon (m^2)
  double xc = 0.0, yc = 0.0;                  ///< mean of the centres (m)
  double width() const { return xmax - xmin; }
  double height() const { return ymax - ymin; }
};

/// Shape of n points (x, y at p[k*stride], p[k*stride+1]), already contiguous
/// (no periodic jumps).  An open chain's area is that of the polygon closed by
/// the chord from its last point to its first.
ChainShape chain_shape(const double *p, int n, int stride, bool closed);

/// True if (x, y) lies inside the polygon of n points (x, y at p[k*stride],
/// p[k*stride+1]; closed by the segment from the last point to the first), by
/// the even-odd rule (crossings of a ray towards +x).  Points exactly on an
/// edge may go either way.  Used by the leak check: a soil particle whose
/// centre is outside its bag's centre polygon has left the bag.
bool inside_polygon(const double *p, int n, int stride, double x, double y);

/// Atom IDs from text: whitespace-separated positive integers, '#' starts a
/// comment to the end of the line.  On failure returns false and sets `error`
/// ("line 3: 'abc' is not a positive integer atom ID").
bool parse_id_list(const std::string &text, std::vector<long> &ids, std::string &error);

/// Reference lengths from text: whitespace-separated finite numbers > 0, '#'
/// starts a comment to the end of the line.  On failure returns false and sets
/// `error` ("line 2: '-1' is not a finite length > 0").
bool parse_length_list(const std::string &text, std::vector<double> &lengths, std::string &error);

/// What is wrong with a chain's list of IDs ("" if nothing): too few atoms for
/// an open (2) or closed (3) chain, an ID listed twice.
std::string chain_problem(const std::vector<long> &ids, bool closed);

}  // namespace core
}  // namespace soilbag

#endif
