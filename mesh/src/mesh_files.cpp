// Format dispatch by file extension, and the VTU writer of 3D meshes.
#include <cstdio>
#include <filesystem>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "mesh_file_helpers.hpp"

namespace coadapt {

namespace {

enum class Format { Medit, Gmsh, Vtu, Unknown };

Format format_of(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".mesh") return Format::Medit;
  if (ext == ".msh") return Format::Gmsh;
  if (ext == ".vtu") return Format::Vtu;
  return Format::Unknown;
}

[[noreturn]] void unknown_format(const std::string& path, bool writing) {
  throw InputError(detail::concat(path, ": unknown mesh format '",
                                  std::filesystem::path(path).extension().string(), "' (",
                                  writing ? ".mesh, .msh or .vtu" : ".mesh or .msh", ")"));
}

}  // namespace

int mesh_file_dimension(const std::string& path) {
  switch (format_of(path)) {
    case Format::Medit: {
      if (medit_dimension(path) == 2) return 2;
      const VolumeMesh m = read_medit_volume_mesh(path);
      if (!m.tetrahedra.empty()) return 3;
      for (const auto& p : m.points)
        if (p[2] != 0) return 3;
      return 2;
    }
    case Format::Gmsh:
      return detail::gmsh_dimension(path);
    default:
      unknown_format(path, false);
  }
}

Mesh read_mesh(const std::string& path, double ridge_angle) {
  switch (format_of(path)) {
    case Format::Medit:
      return read_medit_mesh(path, ridge_angle);
    case Format::Gmsh:
      return read_gmsh_mesh(path, ridge_angle);
    default:
      unknown_format(path, false);
  }
}

VolumeMesh read_volume_mesh(const std::string& path) {
  switch (format_of(path)) {
    case Format::Medit:
      return read_medit_volume_mesh(path);
    case Format::Gmsh:
      return read_gmsh_volume_mesh(path);
    default:
      unknown_format(path, false);
  }
}

void write_mesh(const Mesh& mesh, const std::string& path) {
  switch (format_of(path)) {
    case Format::Medit:
      return write_medit_mesh(mesh, path);
    case Format::Gmsh:
      return write_gmsh_mesh(mesh, path);
    case Format::Vtu:
      return write_vtu(mesh, path);
    default:
      unknown_format(path, true);
  }
}

void write_volume_mesh(const VolumeMesh& mesh, const std::string& path) {
  switch (format_of(path)) {
    case Format::Medit:
      return write_medit_volume_mesh(mesh, path);
    case Format::Gmsh:
      return write_gmsh_volume_mesh(mesh, path);
    case Format::Vtu:
      return write_vtu(mesh, path);
    default:
      unknown_format(path, true);
  }
}

void write_vtu(const VolumeMesh& mesh, const std::string& path) {
  mesh.validate(path);
  const bool tets = !mesh.tetrahedra.empty();
  write_file_atomically(path, [&](std::ostream& o) {
    const std::size_t nc = tets ? mesh.tetrahedra.size() : mesh.triangles.size();
    const int per = tets ? 4 : 3;
    o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" "
         "byte_order=\"LittleEndian\">\n"
      << "<UnstructuredGrid>\n<Piece NumberOfPoints=\"" << mesh.n_vertices()
      << "\" NumberOfCells=\"" << nc
      << "\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const auto& p : mesh.points) {
      for (const double c : p) detail::put_double(o, c), o << ' ';
      o << '\n';
    }
    o << "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int32\" Name=\"connectivity\" "
         "format=\"ascii\">\n";
    for (std::size_t c = 0; c < nc; ++c) {
      if (tets)
        for (const int v : mesh.tetrahedra[c]) o << v << ' ';
      else
        for (const int v : mesh.triangles[c]) o << v << ' ';
      o << '\n';
    }
    o << "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t c = 0; c < nc; ++c) o << per * (c + 1) << '\n';
    o << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (std::size_t c = 0; c < nc; ++c) o << (tets ? 10 : 5) << '\n';
    o << "</DataArray>\n</Cells>\n<CellData>\n<DataArray type=\"Int32\" Name=\""
      << (tets ? "region" : "marker") << "\" format=\"ascii\">\n";
    for (std::size_t c = 0; c < nc; ++c)
      o << (tets ? mesh.tetrahedron_regions[c] : mesh.triangle_markers[c]) << '\n';
    o << "</DataArray>\n</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  });
}

}  // namespace coadapt
