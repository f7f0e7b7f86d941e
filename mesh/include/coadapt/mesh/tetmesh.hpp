#pragma once
/// \file tetmesh.hpp
/// The tetrahedral mesher (Du & Wang's programme): a closed triangulated
/// surface (one or several shells) → a Delaunay tetrahedralization of its
/// vertices (robust Bowyer–Watson insertion with exact predicates) → the
/// surface recovered by Steiner points on the missing edges and faces
/// (conforming) → refinement to a size field → centroidal Voronoi–Delaunay
/// (CVDT) optimisation by Lloyd iteration with density 1/h⁵ → regions by
/// flood fill between the recovered faces.

#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt {

/// A triangulated surface: one or several closed shells, each triangle with
/// a reference (the boundary marker its recovered faces keep).
struct Surface {
  std::vector<Point3> points;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> refs;
};

/// Reads medit `.mesh` (Dimension 3, Triangles with references), STL (ASCII
/// or binary; coincident corners merged exactly) or OFF (polygons split into
/// fans). Throws `InputError` naming the file and the place of the fault.
Surface read_surface(const std::string& path);

/// Writes `s` as medit `.mesh`, ASCII STL or OFF, by the extension.
void write_surface(const Surface& s, const std::string& path);

/// Checks that `s` bounds a volume: no degenerate triangle (exactly
/// collinear corners), no two vertices at the same point, every edge shared
/// by exactly two triangles (closed and edge-manifold), no triangle pair
/// intersecting other than in a shared edge or vertex (exact test). Throws
/// `InputError` naming `what`, the triangles and vertices at fault.
void check_surface(const Surface& s, const std::string& what);

enum class Recovery {
  Conforming,   ///< input faces present as unions of faces (Steiner points on the surface)
  Constrained,  ///< every input triangle present as one face
};

struct TetMeshOptions {
  Recovery recovery = Recovery::Conforming;
  /// Target edge length at a point; empty: from the input's edge lengths
  /// (mean at each vertex), interpolated linearly.
  std::function<double(const Point3&)> size;
  /// Refine to the size and radius–edge bound (false: recovery only).
  bool refine = true;
  /// Largest number of Lloyd (CVDT) iterations after refinement; 0: none.
  int cvdt_iterations = 8;
  /// The iterations stop once the mean of the tetrahedra's mean ratio
  /// reaches this (0: all `cvdt_iterations` are run). It is measured before
  /// the sliver removal, which adds about 0.01: 0.845 aims at 0.85.
  double cvdt_mean_ratio = 0.845;
  /// Largest circumradius / shortest edge accepted by the refinement.
  double radius_edge = 2.0;
  /// Points inside holes (their component gets no tetrahedra) and region
  /// seeds (point, reference); without them components are numbered
  /// 1, 2, … from the outside in.
  std::vector<Point3> holes;
  std::vector<std::pair<Point3, int>> region_seeds;
  /// Largest vertex count the mesher may create (guards against a size
  /// field far finer than intended).
  long long max_vertices = 20'000'000;
  std::function<void(const std::string&)> progress;
};

/// Quality figures of a tetrahedral mesh (degrees; ratios in [0, 1], 1 for
/// the regular tetrahedron).
struct TetQuality {
  int n_tetrahedra = 0;
  double dihedral_min = 0, dihedral_max = 0;
  double radius_ratio_min = 0, radius_ratio_mean = 0;  ///< 3r/R
  double mean_ratio_min = 0, mean_ratio_mean = 0;      ///< 12 (3V)^{2/3} / Σ l²
  int below_10_degrees = 0;                            ///< tetrahedra with a dihedral < 10°
};
TetQuality tet_quality(const VolumeMesh& m);

/// The mean ratio of each tetrahedron, in mesh order (a cell field for VTU).
std::vector<double> tet_mean_ratios(const VolumeMesh& m);

/// Share of edges of length within [h/√2, √2·h] of the size at their midpoint.
double edges_in_size_share(const VolumeMesh& m, const std::function<double(const Point3&)>& size);

struct TetMeshReport {
  int input_vertices = 0, input_triangles = 0, facets = 0, shells = 0;
  int steiner_surface = 0, steiner_interior = 0;  ///< after recovery (before refinement)
  int steiner_conforming = 0;  ///< constrained: surface points of the conforming stage, moved off
  int vertices = 0, tetrahedra = 0, boundary_triangles = 0, regions = 0;
  int cvdt_iterations = 0;                          ///< run
  std::vector<double> cvdt_mean_ratio;              ///< mean of the mean ratio after each iteration
  std::vector<double> cvdt_energy;                  ///< Σ ρ-weighted second moment per iteration
  int flips = 0, moves = 0, sliver_insertions = 0;  ///< of the sliver removal
  double size_share = 0;                            ///< edges_in_size_share against the size used
  TetQuality quality;
  std::vector<std::pair<std::string, double>> times;  ///< seconds per phase
};

/// Meshes the volume bounded by `surface` (checked first). The result has
/// positively oriented tetrahedra (reference = region) and the boundary and
/// interface triangles (reference = the input triangle's).
VolumeMesh tetmesh(const Surface& surface, const TetMeshOptions& options,
                   TetMeshReport* report = nullptr);

/// The Delaunay tetrahedralization of a point set (its convex hull), by the
/// mesher's kernel; duplicate points are merged.
VolumeMesh delaunay_tetrahedralization(const std::vector<Point3>& points);

/// Independent validity of a mesh of `surface`, from the mesh alone: every
/// tetrahedron has positive volume (exact), each face is shared by at most
/// two tetrahedra with opposite orientations, the boundary of the meshed
/// region is exactly the input surface — each input triangle covered by
/// boundary faces lying in it, as one face for `Constrained` — and no
/// boundary face lies outside the input triangles. `tolerance` is relative
/// to the bounding box for points off an input plane (Steiner points are
/// rounded constructions).
MeshCheck check_tetmesh(const VolumeMesh& mesh, const Surface& surface, Recovery recovery,
                        double tolerance = 1e-9);

}  // namespace coadapt
