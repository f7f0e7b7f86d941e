#pragma once
/// \file mesh.hpp
/// `Mesh`: the one 2D triangle mesh type shared by every coadapt algorithm.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace coadapt {

/// A point of the plane, (x, y).
using Point2 = std::array<double, 2>;

/// Topological role of a vertex. Corners never move; boundary vertices move
/// only along their boundary curve (straight or curved, see
/// `boundary_arc_point`); interior vertices move freely.
enum class VertexKind : std::uint8_t { Interior = 0, Boundary = 1, Corner = 2 };

/// Result of `Mesh::check()`: `ok` or the first fault found, located.
struct MeshCheck {
  bool ok = true;
  std::string message;  ///< empty when ok; otherwise names the element/edge/vertex
};

/// A conforming 2D triangle mesh stored as a structure of arrays.
///
/// - `points`: #V by 2 coordinates.
/// - `triangles`: #T by 3 vertex indices (0-based), counter-clockwise.
/// - `triangle_regions`: #T region attributes (0 unless the domain has regions).
/// - `edges`, `edge_markers`: #E marked edges: every boundary edge (one adjacent
///   triangle) must be listed; interior edges may be listed as interface edges.
/// - `vertex_kinds`, `vertex_markers`: #V classification; the marker of a
///   boundary vertex is that of its boundary segment (0 for interior vertices).
///
/// Invariant kept by every mesh operation: `check().ok` (see `validate()`).
struct Mesh {
  std::vector<Point2> points;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> triangle_regions;
  std::vector<std::array<int, 2>> edges;
  std::vector<int> edge_markers;
  std::vector<VertexKind> vertex_kinds;
  std::vector<int> vertex_markers;

  int n_vertices() const { return static_cast<int>(points.size()); }
  int n_triangles() const { return static_cast<int>(triangles.size()); }
  int n_edges() const { return static_cast<int>(edges.size()); }

  /// Checks array sizes and index ranges; exact orientation (every triangle
  /// strictly counter-clockwise: no inverted or degenerate element); no
  /// duplicated triangle; conformity (an edge has one or two triangles, two
  /// only with opposite orientations: manifold); closed boundary (every
  /// boundary edge listed in `edges`, every vertex on an even number of
  /// boundary edges); every vertex used; boundary vertices not `Interior`.
  MeshCheck check() const;

  /// `check()`, throwing `coadapt::InputError` with its message on failure.
  /// \param what names the mesh in the message (a file name, "refined mesh").
  void validate(const std::string& what = "mesh") const;

  /// Derives `vertex_kinds` and `vertex_markers` from the marked edges: a
  /// vertex on two marked edges of one marker that turn by at most
  /// `ridge_angle` degrees is `Boundary` (a point of a straight or curved
  /// boundary line); one where markers change, where the boundary turns by
  /// more (a ridge, as MMG's angle detection), or that is listed in
  /// `required` is a `Corner`; the rest are `Interior`. The angle test, not
  /// exact collinearity: vertices placed on a slanted line by floating-point
  /// interpolation are off it by a rounding error, which must not freeze them.
  void classify_vertices(const std::vector<int>& required = {}, double ridge_angle = 45);

  /// Total area (sum of the triangle areas).
  double area() const;

  /// Fills `triangle_regions` with zeros where it is empty.
  void ensure_regions();
};

/// Signed area of the triangle (a, b, c): positive when counter-clockwise.
/// Floating point; use `orient2d` for decisions.
inline double signed_area(const Point2& a, const Point2& b, const Point2& c) {
  return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

/// MMG's default ridge angle (degrees): a boundary turning by more at a
/// vertex has a corner there.
inline constexpr double kRidgeAngle = 45;

/// The angle (degrees, in [0, 180]) by which the path a → v → b turns at v:
/// 0 when straight on.
double turning_angle(const Point2& a, const Point2& v, const Point2& b);

/// Signed curvature 1/R of the circle through p0, p1, p2: positive when the
/// path p0 → p1 → p2 turns left, 0 when the points are collinear.
double circle_curvature(const Point2& p0, const Point2& p1, const Point2& p2);

/// The point at chord parameter s ∈ [0, 1] of the circular arc from a to b
/// whose signed curvature (as `circle_curvature`, along a → b) is
/// `kappa`: the chord point a + s(b − a) moved along the chord's normal
/// by the arc's offset, computed in a form that is exact for kappa = 0 and
/// loses no digits as kappa → 0.
Point2 arc_point(const Point2& a, const Point2& b, double kappa, double s);

/// The curvatures at a and at b that `boundary_arc_point` blends: those of
/// the circles (prev, a, b) and (a, b, next), the one given for both when
/// the other is null, (0, 0) when both are.
std::array<double, 2> boundary_arc_curvatures(const Point2* prev, const Point2& a, const Point2& b,
                                              const Point2* next);

/// New boundary points between two boundary vertices a and b: the point at
/// chord parameter s of the arc from a to b whose curvature is blended
/// linearly from that of the circle (prev, a, b) at a to that of the circle
/// (a, b, next) at b, `prev` and `next` being the boundary neighbours beyond
/// a and b (null at a corner: then the other circle alone; both null: the
/// straight chord). Points of one circle give points on it to rounding, and
/// collinear points the chord point, so that remeshing keeps boundary
/// vertices on a circular or straight boundary across any number of file
/// round trips; on other smooth curves the point is third-order accurate.
Point2 boundary_arc_point(const Point2* prev, const Point2& a, const Point2& b, const Point2* next,
                          double s);

/// The neighbours of each `Boundary` vertex along the marked edges of its
/// marker ({-1, -1} for other vertices).
std::vector<std::array<int, 2>> boundary_neighbours(const Mesh& mesh);

/// The boundary neighbours beyond a and beyond b of the marked edge (a, b)
/// of `mesh` (null at a corner), from `along` (= `boundary_neighbours(mesh)`).
std::array<const Point2*, 2> boundary_edge_beyond(const Mesh& mesh,
                                                  const std::vector<std::array<int, 2>>& along,
                                                  int a, int b);

/// `boundary_arc_point` on the marked edge (a, b) of `mesh`, with the
/// neighbours `boundary_edge_beyond` gives.
Point2 boundary_edge_point(const Mesh& mesh, const std::vector<std::array<int, 2>>& along, int a,
                           int b, double s);

/// Exact orientation predicate (CGAL): +1 counter-clockwise, -1 clockwise, 0 collinear.
int orient2d(const Point2& a, const Point2& b, const Point2& c);

/// Exact in-circle predicate (CGAL): +1 when d is strictly inside the circle
/// through the counter-clockwise triangle (a, b, c), 0 on it, -1 outside.
int incircle(const Point2& a, const Point2& b, const Point2& c, const Point2& d);

/// Splits every triangle into four by its edge midpoints. Marked edges are
/// split into two edges of the same marker; midpoints of marked edges become
/// `Boundary` vertices of that marker, placed on the boundary curve
/// (`boundary_arc_point`); regions are inherited.
/// The result satisfies `check().ok` when the input does.
Mesh refine_uniform(const Mesh& mesh);

/// Renumbers vertices along a Hilbert curve and sorts triangles by their
/// lowest vertex (and marked edges likewise), for memory locality in
/// assembly and AMG. Deterministic; the mesh stays valid. Returns the new
/// index of each old vertex.
std::vector<int> reorder_for_locality(Mesh& mesh);

/// Where a point lies in a mesh: a triangle and the barycentric weights of
/// its three vertices (clamped to [0, 1] and summing to 1, so a point just
/// outside the mesh is projected onto the nearest point of that triangle).
struct PointLocation {
  int triangle = -1;
  std::array<double, 3> weights{};
};

/// Point location in a mesh by a visibility walk (exact orientation tests,
/// rotating start edge, bounded) from a hint; when the walk leaves the mesh
/// (a hole or a re-entrant boundary between the hint and the point), the
/// triangles near the point (a bucket grid of triangle centroids) and a
/// second walk from the nearest; last, the triangle of least barycentric
/// violation of all. Query
/// points in a spatially coherent order (e.g. the vertices of a
/// Hilbert-ordered mesh) and pass the previous triangle as the hint: each
/// query is then O(1) on average.
class PointLocator {
 public:
  /// Copies the mesh and builds the triangle adjacency.
  explicit PointLocator(const Mesh& mesh);
  PointLocation locate(const Point2& p, int hint = -1) const;
  const Mesh& mesh() const { return mesh_; }

  /// Piecewise-linear interpolation of vertex values at p (updates `hint`).
  double interpolate(const std::vector<double>& vertex_values, const Point2& p, int& hint) const;

 private:
  /// Walks from t towards p; true with t the triangle holding p.
  bool walk(const Point2& p, int& t) const;
  /// The triangle holding p, or else the one of least barycentric violation,
  /// among those with centroids in p's grid cell or the nearest non-empty
  /// ring of cells and the ring beyond.
  int near(const Point2& p) const;
  /// Sum of the negative barycentric coordinates of p in t (0: inside).
  double violation(int t, const Point2& p) const;

  Mesh mesh_;
  std::vector<std::array<int, 3>>
      neighbor_;  ///< triangle across the edge opposite vertex i, -1 at the boundary
  std::vector<int> cell_start_,
      cell_tris_;  ///< per grid cell, the triangles with their centroid there (CSR)
  int gx_ = 0, gy_ = 0;
  double x0_ = 0, y0_ = 0, cell_x_ = 1, cell_y_ = 1;
};

/// Unique undirected edges of the mesh, each as (min, max) vertex index,
/// sorted. #edges by 2.
std::vector<std::array<int, 2>> unique_edges(const Mesh& mesh);

}  // namespace coadapt
