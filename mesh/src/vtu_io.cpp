#include <cstdio>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"

namespace coadapt {

void write_vtu(const Mesh& mesh, const std::string& path,
               const std::map<std::string, std::vector<double>>& point_data,
               const std::map<std::string, std::vector<double>>& cell_data,
               const std::map<std::string, std::vector<std::array<double, 3>>>& point_tensors) {
  for (const auto& [name, v] : point_data)
    COADAPT_CHECK(static_cast<int>(v.size()) == mesh.n_vertices(), "VTU point field '", name,
                  "' has ", v.size(), " values for ", mesh.n_vertices(), " vertices");
  for (const auto& [name, v] : point_tensors)
    COADAPT_CHECK(static_cast<int>(v.size()) == mesh.n_vertices(), "VTU tensor field '", name,
                  "' has ", v.size(), " values for ", mesh.n_vertices(), " vertices");
  for (const auto& [name, v] : cell_data)
    COADAPT_CHECK(static_cast<int>(v.size()) == mesh.n_triangles(), "VTU cell field '", name,
                  "' has ", v.size(), " values for ", mesh.n_triangles(), " triangles");
  write_file_atomically(path, [&](std::ostream& o) {
    char buf[96];
    auto num = [&](double x) {
      std::snprintf(buf, sizeof buf, "%.9g ", x);
      o << buf;
    };
    o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" "
         "byte_order=\"LittleEndian\">\n"
      << "<UnstructuredGrid>\n<Piece NumberOfPoints=\"" << mesh.n_vertices()
      << "\" NumberOfCells=\"" << mesh.n_triangles()
      << "\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const auto& p : mesh.points) {
      num(p[0]);
      num(p[1]);
      o << "0\n";
    }
    o << "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int32\" Name=\"connectivity\" "
         "format=\"ascii\">\n";
    for (const auto& t : mesh.triangles) o << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
    o << "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
    for (int t = 0; t < mesh.n_triangles(); ++t) o << 3 * (t + 1) << '\n';
    o << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (int t = 0; t < mesh.n_triangles(); ++t) o << "5\n";
    o << "</DataArray>\n</Cells>\n<PointData>\n";
    for (const auto& [name, v] : point_data) {
      o << "<DataArray type=\"Float64\" Name=\"" << name << "\" format=\"ascii\">\n";
      for (const double x : v) num(x), o << '\n';
      o << "</DataArray>\n";
    }
    for (const auto& [name, v] : point_tensors) {
      o << "<DataArray type=\"Float64\" Name=\"" << name
        << "\" NumberOfComponents=\"9\" format=\"ascii\">\n";
      for (const auto& m : v) {
        num(m[0]), num(m[1]), num(0), num(m[1]), num(m[2]), num(0), num(0), num(0), num(0);
        o << '\n';
      }
      o << "</DataArray>\n";
    }
    o << "</PointData>\n<CellData>\n";
    for (const auto& [name, v] : cell_data) {
      o << "<DataArray type=\"Float64\" Name=\"" << name << "\" format=\"ascii\">\n";
      for (const double x : v) num(x), o << '\n';
      o << "</DataArray>\n";
    }
    o << "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  });
}

}  // namespace coadapt
