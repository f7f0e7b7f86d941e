#pragma once
// The boundary geometry a remesh follows: the marked edges of a reference
// mesh (the remesher's input, or the loop's initial mesh) with the arcs
// through their vertices (`boundary_arc_point`). New boundary points, first
// placed by the local rule (arcs through the working mesh's own boundary
// neighbours), are projected onto it: the working mesh may be much coarser
// than the reference, and arcs through coarse neighbours drift from a
// curve whose curvature varies (an airfoil's nose). Private to coadapt::mesh.

#include <array>
#include <vector>

#include "coadapt/mesh/mesh.hpp"

namespace coadapt::detail {

class BoundaryReference {
 public:
  /// From the marked edges of `mesh` (straight or curved by its vertex kinds).
  explicit BoundaryReference(const Mesh& mesh);

  /// The point of the reference curve of `marker` nearest to x, when one is
  /// within `reach` of it; otherwise x. (A point near a sharp corner could
  /// be nearer to the other side of it: the reach keeps it on its own side.)
  Point2 project(const Point2& x, int marker, double reach) const;

 private:
  struct Edge {
    Point2 a, b;
    double kappa_a = 0, kappa_b = 0;  ///< the arc's curvature at a and b (along a → b)
    int marker = 0;
  };
  void cells_of(const Edge& e, int& i0, int& i1, int& j0, int& j1) const;
  std::vector<Edge> edges_;
  // A bucket grid of the edges' bounding boxes (CSR).
  double x0_ = 0, y0_ = 0, cell_ = 1;
  int nx_ = 1, ny_ = 1;
  std::vector<int> start_, items_;
};

}  // namespace coadapt::detail
