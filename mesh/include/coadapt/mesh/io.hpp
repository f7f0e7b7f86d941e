#pragma once
/// \file io.hpp
/// Mesh and vertex-field files: medit `.mesh` / `.sol` (the format of MMG,
/// 2D and 3D), Gmsh `.msh` (through the gmsh library), VTU (write only), the
/// extension-dispatching `read_mesh` / `write_mesh`, and the atomic-write
/// helper every coadapt writer goes through.

#include <array>
#include <functional>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt {

/// Writes a file atomically: `writer` fills a temporary file beside `path`,
/// which is renamed onto `path` only when everything was written. On failure
/// the temporary is removed, `path` is untouched, and `InputError` names the file.
void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& writer);

/// The same for writers that need a file name (a library or a program
/// writing the file itself): `writer(tmp)` must create the temporary `tmp`
/// (`path` + ".tmp.PID" + `suffix`, e.g. an extension the writer needs).
void write_path_atomically(const std::string& path,
                           const std::function<void(const std::string&)>& writer,
                           const std::string& suffix = "");

/// Reads an ASCII medit mesh (`MeshVersionFormatted 1|2`, `Dimension 2`, or
/// `Dimension 3` with every z = 0 as Gmsh writes 2D meshes; `Vertices`,
/// `Edges`, `Triangles`, `Corners`, `RequiredVertices`; MMG's `Ridges`,
/// `Required*`, `Normals`, `Tangents` sections and FreeFem/BAMG's
/// `Identifier`, `Geometry`, `SubDomainFrom*`, `*OnGeometric*` are skipped).
/// Edge references become boundary markers, triangle references regions;
/// corners and required vertices become `Corner`s, and so do vertices where
/// markers meet. A file without either section also gets corners where the
/// boundary turns by more than `ridge_angle` degrees (`Mesh::classify_vertices`);
/// a file that declares its corners (as coadapt and MMG write them) keeps
/// exactly those. A file without `Edges`
/// gets its boundary edges with marker 1. A mesh wholly clockwise is
/// reoriented. The result is validated; errors name the file and line.
Mesh read_medit_mesh(const std::string& path, double ridge_angle = kRidgeAngle);

/// Reads a `Dimension 3` medit mesh (`Vertices`, `Edges`, `Triangles`,
/// `Tetrahedra`, `Corners`, `RequiredVertices`; MMG's other sections are
/// skipped). A mesh whose tetrahedra are all negatively oriented is
/// reoriented; the result is validated (`VolumeMesh::check`).
VolumeMesh read_medit_volume_mesh(const std::string& path);

/// Writes a `Dimension 3` medit mesh (validated first; 17 digits).
void write_medit_volume_mesh(const VolumeMesh& mesh, const std::string& path);

/// The `Dimension` (2 or 3) of a medit `.mesh` or `.sol` file.
int medit_dimension(const std::string& path);

/// Writes `mesh` as an ASCII medit mesh (1-based; corners listed as `Corners`
/// and `RequiredVertices`). Coordinates are written with 17 significant
/// digits so that a round trip is exact.
void write_medit_mesh(const Mesh& mesh, const std::string& path);

/// Values at vertices: `n` vertices with `width()` numbers each, row-major.
struct VertexField {
  /// medit solution type: 1 scalar, 3 symmetric tensor.
  int type = 1;
  /// In 2D a tensor is (m11, m12, m22). In 3D it is kept in MMG's memory
  /// order (m11, m12, m13, m22, m23, m33); the file order of medit and MMG
  /// is (m11, m12, m22, m13, m23, m33): the readers and writers swap.
  std::vector<double> values;
  int dimension = 2;  ///< 2 or 3
  int width() const { return type == 1 ? 1 : (dimension == 3 ? 6 : 3); }
  int n_vertices() const { return static_cast<int>(values.size()) / width(); }
};

/// Reads a medit `.sol` file with one `SolAtVertices` field of type 1 or 3,
/// 2D or 3D. Errors name the file and line (wrong counts, non-numbers,
/// non-finite).
VertexField read_medit_sol(const std::string& path);

/// Writes a medit `.sol` file (17 significant digits; MMG's tensor order).
void write_medit_sol(const VertexField& field, const std::string& path);

/// Reads a Gmsh `.msh` file (ASCII or binary, format 2.2 or 4.x) with the
/// gmsh library, as a 2D mesh: 3-node triangles (region: the physical tag of
/// their surface, 0 without one), 2-node lines (marker: the physical tag of
/// their curve, else the curve's tag), points (corners); every node at
/// z = 0. Nodes no triangle uses are dropped; a wholly clockwise mesh is
/// reoriented; a mesh without lines gets its boundary with marker 1. Other
/// element types are rejected by name. Corners as `read_medit_mesh`, point
/// elements declaring them. The result is validated.
Mesh read_gmsh_mesh(const std::string& path, double ridge_angle = kRidgeAngle);

/// Reads a Gmsh `.msh` file as a 3D mesh: 4-node tetrahedra (region: the
/// physical tag of their volume, 0 without one), triangles (marker), lines
/// (marker), points (corners). Validated.
VolumeMesh read_gmsh_volume_mesh(const std::string& path);

/// Writes a Gmsh 4.1 ASCII `.msh` file with the gmsh library: one discrete
/// surface per region (physical group = the region when > 0), one curve per
/// boundary marker (physical group = the marker, which must be > 0), corners
/// as points of physical group 1 "corners". Atomic.
void write_gmsh_mesh(const Mesh& mesh, const std::string& path);

/// Writes a 3D mesh as a Gmsh 4.1 ASCII `.msh` file (volumes per region,
/// surfaces per triangle marker, curves per edge marker; markers > 0). Atomic.
void write_gmsh_volume_mesh(const VolumeMesh& mesh, const std::string& path);

/// Spatial dimension of a mesh file by its extension: medit `.mesh` (its
/// `Dimension`, or 2 when a Dimension 3 file has no tetrahedra and all z = 0)
/// or Gmsh `.msh` (3 when it has tetrahedra or a node off z = 0).
int mesh_file_dimension(const std::string& path);

/// Reads a 2D mesh from `.mesh` (medit) or `.msh` (Gmsh); other extensions
/// are an `InputError` naming the file.
Mesh read_mesh(const std::string& path, double ridge_angle = kRidgeAngle);
/// Reads a 3D mesh from `.mesh` or `.msh`.
VolumeMesh read_volume_mesh(const std::string& path);

/// Writes a 2D mesh as `.mesh`, `.msh` or `.vtu`, chosen by the extension.
void write_mesh(const Mesh& mesh, const std::string& path);
/// Writes a 3D mesh as `.mesh`, `.msh` or `.vtu`, chosen by the extension.
void write_volume_mesh(const VolumeMesh& mesh, const std::string& path);

/// Writes an ASCII VTU (ParaView) file of the mesh with per-vertex fields
/// (`point_data`: #V values each; `point_tensors`: #V symmetric tensors
/// (m11, m12, m22), written as full 3×3 tensors) and per-triangle fields
/// (`cell_data`: #T values each). Atomic like every writer.
void write_vtu(const Mesh& mesh, const std::string& path,
               const std::map<std::string, std::vector<double>>& point_data = {},
               const std::map<std::string, std::vector<double>>& cell_data = {},
               const std::map<std::string, std::vector<std::array<double, 3>>>& point_tensors = {});

/// Writes an ASCII VTU file of a 3D mesh: its tetrahedra (VTK_TETRA), or its
/// triangles when it has none, with `region` (or `marker`) as cell data.
void write_vtu(const VolumeMesh& mesh, const std::string& path);

}  // namespace coadapt
