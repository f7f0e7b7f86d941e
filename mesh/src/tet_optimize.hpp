#pragma once
// Sliver removal after the CVDT: a Delaunay mesh keeps its slivers (four
// nearly co-circular points), so the last step leaves the Delaunay property
// and improves the worst tetrahedra by flips (2-3, 3-2, 4-4) and vertex
// moves, each accepted only when every new tetrahedron is positively
// oriented (exact test) and the local minimum quality rises.
#include <functional>
#include <vector>

#include "tet_delaunay.hpp"

namespace coadapt::detail {

/// min over the six dihedral angles θ of sin θ: 0 for flat tetrahedra and
/// for those with an angle near 180°, √(8/9) for the regular one.
double min_dihedral_sine(const Point3& a, const Point3& b, const Point3& c, const Point3& d);

struct SliverGuards {
  /// Face `face` of tetrahedron `t` is part of the surface: never flipped.
  std::function<bool(int t, int face)> constraint_face;
  /// Edge (a, b) is a surface segment: never removed.
  std::function<bool(int a, int b)> segment;
  /// Vertex v may move (interior vertices).
  std::function<bool(int v)> movable;
  /// Told of each vertex the sliver removal adds (an interior point).
  std::function<void(int v)> added;
  /// The flips also work outside the meshed regions (tag 0), as the
  /// constrained recovery needs there.
  bool outside_too = false;
};

struct SliverStats {
  int flips23 = 0, flips32 = 0, flips44 = 0, moves = 0, insertions = 0, passes = 0;
};

/// Tetrahedra with tag > 0 whose minimum dihedral sine is below
/// sin(target_degrees) are worked on, for at most `passes` sweeps.
SliverStats remove_slivers(Delaunay3& dt, const SliverGuards& guards, double target_degrees,
                           int passes);

/// The single operations (exposed for the tests). Each returns true when
/// it was valid, improved the minimum quality and was applied; `force`
/// applies any valid one.
bool flip23(Delaunay3& dt, int t, int face, const SliverGuards& g, bool force = false);
/// `start`: a tetrahedron holding the edge (a, b), if known.
bool flip32(Delaunay3& dt, int a, int b, const SliverGuards& g, bool force = false, int start = -1);
bool flip44(Delaunay3& dt, int a, int b, const SliverGuards& g, bool force = false, int start = -1);
/// Inserts an interior point near tetrahedron t (its centroid, or a
/// surface face's centroid moved inwards) in a cavity that never crosses
/// the surface and is star-shaped, when that raises the local minimum.
bool insert_to_improve(Delaunay3& dt, int t, const SliverGuards& g);

}  // namespace coadapt::detail
