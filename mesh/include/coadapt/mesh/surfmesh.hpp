#pragma once
/// \file surfmesh.hpp
/// Surface meshing by anisotropic centroidal Voronoi tessellation (ACVT)
/// restricted to a surface: the geometry (an implicit surface, a built-in
/// shape or a triangulated surface taken as the geometry), a metric of
/// space restricted to the surface's tangent planes, a metric remesher on
/// the surface (splits, collapses, metric-Delaunay flips, every vertex
/// projected onto the geometry) and the ACVT optimisation of the vertices as
/// generators of Voronoi regions restricted to the surface, by Lloyd
/// iteration or L-BFGS on the same energy.

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "coadapt/mesh/metric3.hpp"
#include "coadapt/mesh/tetmesh.hpp"

namespace coadapt {

/// A triangulated surface with its feature curves: boundary and ridge
/// edges (pairs of vertex indices) and the corners where they end or turn.
struct FeaturedSurface {
  Surface surface;
  std::vector<std::array<int, 2>> features;
  std::vector<int> corners;
  /// Optional, one per vertex: the geometry's piece under it, a hint for
  /// SurfaceGeometry::project (a triangulated geometry's own triangles).
  std::vector<int> pieces;
};

/// The geometry a surface mesh approximates.
class SurfaceGeometry {
 public:
  virtual ~SurfaceGeometry() = default;
  /// A point of the surface near p: implicit surfaces by Newton steps along
  /// ∇f, triangulated ones by the closest point.
  virtual Point3 project(const Point3& p) const = 0;
  /// project(p), with the normal there (one query for triangulated surfaces).
  virtual Point3 project(const Point3& p, Point3* normal) const {
    const Point3 q = project(p);
    *normal = this->normal(q);
    return q;
  }
  /// As project(p, normal), with `*hint` a piece of the geometry near p
  /// (−1: none) that is updated to the piece of the result: a triangulated
  /// geometry's triangle, so that a vertex moved a little is found at once.
  virtual Point3 project(const Point3& p, Point3* normal, int* hint) const {
    (void)hint;
    return project(p, normal);
  }
  /// The unit normal near p (outward for closed surfaces: ∇f for f > 0 outside).
  virtual Point3 normal(const Point3& p) const = 0;
  /// Principal curvatures k₁, k₂ and their unit directions at a surface point.
  struct Curvature {
    std::array<double, 2> k{0, 0};
    std::array<Point3, 2> directions{};
  };
  virtual Curvature curvature(const Point3& p) const = 0;
  /// curvature(p), with the normal there (one query for triangulated surfaces).
  virtual Curvature curvature(const Point3& p, Point3* normal) const {
    *normal = this->normal(p);
    return curvature(p);
  }
  /// A point of the feature curves (boundary of an open surface, ridges of a
  /// triangulated one) near p. \pre has_features().
  virtual Point3 project_to_feature(const Point3& p) const { return p; }
  virtual bool has_features() const { return false; }
  /// A first triangulation with edges of about `h`, consistently oriented,
  /// with the geometry's feature curves marked.
  virtual FeaturedSurface initial(double h) const = 0;
  /// Bounding box x0, x1, y0, y1, z0, z1.
  virtual std::array<double, 6> box() const = 0;
  /// Distance from p to the surface (|p − project(p)| unless known exactly).
  virtual double distance(const Point3& p) const;
  /// A short description for reports ("torus(1,0.3)", "implicit", a file name).
  virtual std::string name() const = 0;
};

/// The zero set of f in a box, outward where f > 0. `what` names f in
/// messages. \throws InputError when f has no zero in the box (sampled on
/// the grid `initial` uses).
std::unique_ptr<SurfaceGeometry> implicit_geometry(std::function<double(const Point3&)> f,
                                                   const std::array<double, 6>& box,
                                                   const std::string& what);
/// `torus(R, r)` (axis z), `sphere(r)`, `ellipsoid(a, b, c)`, `saddle(L)`
/// (z = x² − y² over [−L, L]², its boundary curve kept), centred at the origin.
/// \throws InputError naming the spec when it is not one of them.
std::unique_ptr<SurfaceGeometry> shape_geometry(const std::string& spec);
/// A triangulated surface as the geometry (closed, or bounded with its
/// boundary kept; edges whose dihedral angle exceeds `ridge_angle` degrees
/// are ridges and kept). \throws InputError for degenerate triangles,
/// duplicate vertices, non-manifold edges or inconsistent orientation,
/// naming `what` and the place; for an open surface when `require_closed`.
std::unique_ptr<SurfaceGeometry> triangulated_geometry(const Surface& s, const std::string& what,
                                                       double ridge_angle = 45,
                                                       bool require_closed = false);

/// The metric for a chordal deviation ε: sizes √(3ε/|κᵢ|) along the
/// principal directions (h_max where flat), clipped to [h_min, h_max] and to
/// `max_anisotropy`. √(3ε/κ), not the sagitta's √(8ε/κ): a unit mesh's
/// edges reach √2 and its triangles' interiors deviate most.
Tensor3 chordal_metric(const SurfaceGeometry::Curvature& c, const Point3& normal, double epsilon,
                       double h_min, double h_max, double max_anisotropy);

struct SurfMeshOptions {
  enum class Method { Lloyd, Lbfgs } method = Method::Lbfgs;
  int acvt_iterations = 20;  ///< ACVT iterations after the remeshing passes
  /// > 0: exactly this many vertices (the metric scaled to it by its
  /// complexity, then single splits or collapses).
  int vertices = 0;
  /// Reference triangles per vertex, at least: the mesh's triangles (two per
  /// vertex) are split into 4 until there are this many. Each reference
  /// triangle's part in each Voronoi region is integrated exactly, so a
  /// coarse reference suffices where point samples would need many more.
  int samples_per_vertex = 8;
  /// Largest vertex count the metric may ask for (its complexity on the
  /// first triangulation); beyond it the mesher refuses with InputError.
  long long max_vertices = 20'000'000;
  /// The report's figures of the result (SurfMeshReport::quality, the
  /// Hausdorff distance among them): off when nobody reads them, since the
  /// distance both ways costs as much as a remeshing pass.
  bool measure = true;
  std::function<void(const std::string&)> progress;
};

/// Figures of a surface mesh against a metric and a geometry.
struct SurfMeshQuality {
  int vertices = 0, triangles = 0, edges = 0;
  int genus = 0, boundary_loops = 0, components = 0;
  bool closed = false, manifold = false, oriented = false;
  double unit_edge_share = 0;  ///< metric lengths in [1/√2, √2]
  double length_min = 0, length_mean = 0, length_max = 0;
  double quality_min = 0, quality_mean = 0;  ///< 4√3 |T|_M / Σ ℓ²_M, mean metric
  double angle_min_deg = 0;
  double hausdorff = 0;  ///< both ways, relative to the bounding-box diagonal
  double complexity = 0, expected_vertices = 0;
};

struct SurfMeshReport {
  int initial_vertices = 0, reference_triangles = 0;
  int splits = 0, collapses = 0, flips = 0, moves = 0, rejected_moves = 0;
  double metric_scale = 1;
  std::vector<double> energy;  ///< ACVT energy: start, then after each iteration
  SurfMeshQuality quality;
  std::vector<std::pair<std::string, double>> times;
};

using MetricFunction3 = std::function<Tensor3(const Point3&)>;

/// Meshes the geometry for the metric: initial triangulation, remeshing to
/// unit edge lengths, ACVT optimisation with metric-Delaunay flips, and the
/// exact count when asked. Every triangle is positively oriented against the
/// geometry's normal (exact orientation test) after every operation.
Surface surfmesh(const SurfaceGeometry& geometry, const MetricFunction3& metric,
                 const SurfMeshOptions& options, SurfMeshReport* report = nullptr);

/// Measures `mesh` against the metric and the geometry.
SurfMeshQuality measure_surface(const Surface& mesh, const SurfaceGeometry& geometry,
                                const MetricFunction3& metric);

namespace detail {
/// The restricted-Voronoi machinery, exposed for tests: points (with a
/// metric each) assigned to the nearest generator in the point's metric by a
/// greedy walk over the mesh's vertex graph from `start`.
std::vector<int> assign_samples(const std::vector<Point3>& samples,
                                const std::vector<Tensor3>& metrics,
                                const std::vector<Point3>& generators,
                                const std::vector<std::vector<int>>& neighbours,
                                std::vector<int> start);
}  // namespace detail

}  // namespace coadapt
