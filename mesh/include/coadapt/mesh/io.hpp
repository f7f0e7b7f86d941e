#pragma once
/// \file io.hpp
/// Mesh and vertex-field files: medit `.mesh` / `.sol` (the format of MMG),
/// and the atomic-write helper every coadapt writer goes through.

#include <array>
#include <functional>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "coadapt/mesh/mesh.hpp"

namespace coadapt {

/// Writes a file atomically: `writer` fills a temporary file beside `path`,
/// which is renamed onto `path` only when everything was written. On failure
/// the temporary is removed, `path` is untouched, and `InputError` names the file.
void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& writer);

/// Reads an ASCII medit mesh (`MeshVersionFormatted 1|2`, `Dimension 2`,
/// `Vertices`, `Edges`, `Triangles`, `Corners`, `RequiredVertices`, `Ridges`).
/// Edge references become boundary markers, triangle references regions;
/// corners and required vertices become `Corner`s. A file without `Edges`
/// gets its boundary edges with marker 1. A mesh wholly clockwise is
/// reoriented. The result is validated; errors name the file and line.
Mesh read_medit_mesh(const std::string& path);

/// Writes `mesh` as an ASCII medit mesh (1-based; corners listed as `Corners`
/// and `RequiredVertices`). Coordinates are written with 17 significant
/// digits so that a round trip is exact.
void write_medit_mesh(const Mesh& mesh, const std::string& path);

/// Values at vertices: `n` vertices with `width()` numbers each, row-major.
struct VertexField {
  /// medit solution type: 1 scalar, 3 symmetric tensor (2D order m11 m12 m22).
  int type = 1;
  std::vector<double> values;
  int width() const { return type == 1 ? 1 : 3; }
  int n_vertices() const { return static_cast<int>(values.size()) / width(); }
};

/// Reads a medit `.sol` file with one `SolAtVertices` field of type 1 or 3
/// (2D). Errors name the file and line (wrong counts, non-numbers, non-finite).
VertexField read_medit_sol(const std::string& path);

/// Writes a medit `.sol` file (2D, 17 significant digits).
void write_medit_sol(const VertexField& field, const std::string& path);

/// Writes an ASCII VTU (ParaView) file of the mesh with per-vertex fields
/// (`point_data`: #V values each; `point_tensors`: #V symmetric tensors
/// (m11, m12, m22), written as full 3×3 tensors) and per-triangle fields
/// (`cell_data`: #T values each). Atomic like every writer.
void write_vtu(const Mesh& mesh, const std::string& path,
               const std::map<std::string, std::vector<double>>& point_data = {},
               const std::map<std::string, std::vector<double>>& cell_data = {},
               const std::map<std::string, std::vector<std::array<double, 3>>>& point_tensors = {});

}  // namespace coadapt
