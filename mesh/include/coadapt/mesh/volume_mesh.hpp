#pragma once
/// \file volume_mesh.hpp
/// `VolumeMesh`: a 3D tetrahedral (or surface triangle) mesh as files carry
/// it — medit `.mesh` with `Dimension 3` and Gmsh `.msh`. coadapt's solvers
/// and remesher are 2D; this type exists so that 3D meshes and metrics move
/// between coadapt, MMG and Gmsh checked and unchanged (`coadapt convert`).

#include <array>
#include <string>
#include <vector>

#include "coadapt/mesh/mesh.hpp"

namespace coadapt {

/// A point of space, (x, y, z).
using Point3 = std::array<double, 3>;

/// A 3D mesh stored as a structure of arrays (0-based indices).
///
/// - `points`, `vertex_refs`: #V coordinates and medit vertex references.
/// - `tetrahedra`, `tetrahedron_regions`: #Tet positively oriented
///   tetrahedra (det(b−a, c−a, d−a) > 0, the medit/MMG convention) and
///   their region references. Empty for a surface mesh.
/// - `triangles`, `triangle_markers`: boundary/interface faces (for a
///   surface mesh: the surface) and their references.
/// - `edges`, `edge_markers`: ridges or feature edges.
/// - `corners`: required vertices.
struct VolumeMesh {
  std::vector<Point3> points;
  std::vector<int> vertex_refs;
  std::vector<std::array<int, 4>> tetrahedra;
  std::vector<int> tetrahedron_regions;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> triangle_markers;
  std::vector<std::array<int, 2>> edges;
  std::vector<int> edge_markers;
  std::vector<int> corners;

  int n_vertices() const { return static_cast<int>(points.size()); }
  int n_tetrahedra() const { return static_cast<int>(tetrahedra.size()); }
  int n_triangles() const { return static_cast<int>(triangles.size()); }

  /// Checks array sizes, finite coordinates, index ranges; exact orientation
  /// (CGAL): every tetrahedron strictly positive (no inverted or degenerate
  /// element), no degenerate (collinear) triangle; no duplicated element;
  /// with tetrahedra: a face is shared by at most two tetrahedra with
  /// opposite orientations, every listed triangle is a face of a
  /// tetrahedron, and every edge of the boundary surface has exactly two
  /// boundary faces (no non-manifold edge); without tetrahedra: an edge of
  /// the surface has at most two triangles. Every vertex is used.
  MeshCheck check() const;

  /// `check()`, throwing `coadapt::InputError` naming `what` on failure.
  void validate(const std::string& what = "mesh") const;

  /// Total volume of the tetrahedra.
  double volume() const;
};

/// Exact 3D orientation (CGAL): +1 when det(b−a, c−a, d−a) > 0, −1 when
/// negative, 0 when the four points are coplanar.
int orient3d(const Point3& a, const Point3& b, const Point3& c, const Point3& d);

/// Exact collinearity of three points of space (CGAL).
bool collinear3d(const Point3& a, const Point3& b, const Point3& c);

}  // namespace coadapt
