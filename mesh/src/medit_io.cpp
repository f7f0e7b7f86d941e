#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "coadapt/mesh/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "token_reader.hpp"

namespace coadapt {

void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& writer) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  if (target.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(target.parent_path(), ec);
    COADAPT_CHECK(!ec, path, ": cannot create directory ", target.parent_path().string(), ": ",
                  ec.message());
  }
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  bool ok = false;
  try {
    std::ofstream out(tmp, std::ios::binary);
    COADAPT_CHECK(out.good(), path, ": cannot open for writing");
    writer(out);
    out.flush();
    ok = out.good();
    out.close();
    ok = ok && !out.fail();
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  if (!ok) {
    std::remove(tmp.c_str());
    throw InputError(detail::concat(path, ": write failed (disk full or not writable?)"));
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw InputError(detail::concat(path, ": cannot rename the temporary file: ", ec.message()));
  }
}

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

void put_double(std::ostream& out, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  out << buf;
}

/// Reads the common header: `MeshVersionFormatted v` and `Dimension d`.
void read_header(detail::TokenReader& in, int& dimension) {
  dimension = 0;
  while (!in.done()) {
    const std::string kw = lower(in.peek());
    if (kw == "meshversionformatted") {
      in.next("keyword");
      in.next_int_in("MeshVersionFormatted", 1, 4);
    } else if (kw == "dimension") {
      in.next("keyword");
      dimension = static_cast<int>(in.next_int_in("Dimension", 2, 3));
    } else {
      break;
    }
  }
  COADAPT_CHECK(dimension != 0, in.where(), "missing 'Dimension' before '",
                in.done() ? std::string("end of file") : in.peek(), "'");
  COADAPT_CHECK(dimension == 2, in.where(),
                "Dimension 3 files are not supported yet (coadapt meshes are 2D)");
}

}  // namespace

Mesh read_medit_mesh(const std::string& path) {
  detail::TokenReader in(path);
  int dim = 0;
  read_header(in, dim);
  Mesh mesh;
  std::vector<int> required, vertex_refs;
  bool has_edges = false, ended = false;
  while (!in.done() && !ended) {
    const int line = in.line();
    const std::string kw = lower(in.next("keyword"));
    const auto count = [&](const char* what) {
      return static_cast<int>(in.next_int_in(what, 0, 200000000));
    };
    if (kw == "vertices") {
      COADAPT_CHECK(mesh.points.empty(), path, ":", line, ": second 'Vertices' section");
      const int n = count("vertex count");
      mesh.points.resize(n);
      vertex_refs.resize(n);
      for (int i = 0; i < n; ++i) {
        mesh.points[i][0] = in.next_double("vertex x");
        mesh.points[i][1] = in.next_double("vertex y");
        vertex_refs[i] = static_cast<int>(in.next_int("vertex reference"));
      }
    } else if (kw == "edges") {
      has_edges = true;
      const int n = count("edge count");
      const int nv = mesh.n_vertices();
      for (int i = 0; i < n; ++i) {
        const int a = static_cast<int>(in.next_int_in("edge vertex", 1, nv)) - 1;
        const int b = static_cast<int>(in.next_int_in("edge vertex", 1, nv)) - 1;
        const int ref = static_cast<int>(in.next_int("edge reference"));
        mesh.edges.push_back({a, b});
        mesh.edge_markers.push_back(ref);
      }
    } else if (kw == "triangles") {
      const int n = count("triangle count");
      const int nv = mesh.n_vertices();
      mesh.triangles.reserve(n);
      for (int i = 0; i < n; ++i) {
        std::array<int, 3> t{};
        for (auto& v : t) v = static_cast<int>(in.next_int_in("triangle vertex", 1, nv)) - 1;
        mesh.triangles.push_back(t);
        mesh.triangle_regions.push_back(static_cast<int>(in.next_int("triangle reference")));
      }
    } else if (kw == "corners" || kw == "requiredvertices") {
      const int n = count("vertex count");
      for (int i = 0; i < n; ++i)
        required.push_back(static_cast<int>(in.next_int_in("vertex", 1, mesh.n_vertices())) - 1);
    } else if (kw == "ridges" || kw == "requirededges") {
      const int n = count("edge count");
      for (int i = 0; i < n; ++i) in.next_int("edge index");
    } else if (kw == "end") {
      ended = true;
    } else if (kw == "tetrahedra" || kw == "quadrilaterals" || kw == "hexahedra") {
      throw InputError(detail::concat(path, ":", line, ": '", kw,
                                      "' elements are not supported in a 2D mesh"));
    } else {
      throw InputError(detail::concat(path, ":", line, ": unknown medit keyword '", kw, "'"));
    }
  }
  COADAPT_CHECK(!mesh.points.empty(), path, ": no 'Vertices' section");
  COADAPT_CHECK(!mesh.triangles.empty(), path, ": no 'Triangles' section");

  // A wholly clockwise mesh (another tool's convention) is reoriented.
  const bool all_cw = std::all_of(mesh.triangles.begin(), mesh.triangles.end(), [&](const auto& t) {
    return orient2d(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]]) < 0;
  });
  if (all_cw)
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);

  if (!has_edges) {
    // Derive the boundary: edges with one triangle, marker 1.
    std::vector<std::pair<std::pair<int, int>, int>> half;
    for (const auto& t : mesh.triangles)
      for (int i = 0; i < 3; ++i) {
        const int a = t[i], b = t[(i + 1) % 3];
        half.push_back({{std::min(a, b), std::max(a, b)}, a});
      }
    std::sort(half.begin(), half.end());
    for (std::size_t i = 0; i < half.size();) {
      std::size_t j = i;
      while (j < half.size() && half[j].first == half[i].first) ++j;
      if (j - i == 1) {
        const int a = half[i].second;
        const int b = a == half[i].first.first ? half[i].first.second : half[i].first.first;
        mesh.edges.push_back({a, b});
        mesh.edge_markers.push_back(1);
      }
      i = j;
    }
  }
  mesh.classify_vertices(required);
  // A corner joins several markers: keep the one the file gives when it is one of them.
  for (int e = 0; e < mesh.n_edges(); ++e)
    for (const int v : mesh.edges[e])
      if (mesh.vertex_kinds[v] == VertexKind::Corner && vertex_refs[v] == mesh.edge_markers[e])
        mesh.vertex_markers[v] = vertex_refs[v];
  mesh.validate(path);
  return mesh;
}

void write_medit_mesh(const Mesh& mesh, const std::string& path) {
  write_file_atomically(path, [&](std::ostream& out) {
    out << "MeshVersionFormatted 2\n\nDimension 2\n\nVertices\n" << mesh.n_vertices() << "\n";
    for (int v = 0; v < mesh.n_vertices(); ++v) {
      put_double(out, mesh.points[v][0]);
      out << ' ';
      put_double(out, mesh.points[v][1]);
      out << ' ' << mesh.vertex_markers[v] << '\n';
    }
    out << "\nEdges\n" << mesh.n_edges() << "\n";
    for (int e = 0; e < mesh.n_edges(); ++e)
      out << mesh.edges[e][0] + 1 << ' ' << mesh.edges[e][1] + 1 << ' ' << mesh.edge_markers[e]
          << '\n';
    out << "\nTriangles\n" << mesh.n_triangles() << "\n";
    const bool regions = mesh.triangle_regions.size() == mesh.triangles.size();
    for (int t = 0; t < mesh.n_triangles(); ++t) {
      const auto& tri = mesh.triangles[t];
      out << tri[0] + 1 << ' ' << tri[1] + 1 << ' ' << tri[2] + 1 << ' '
          << (regions ? mesh.triangle_regions[t] : 0) << '\n';
    }
    std::vector<int> corners;
    for (int v = 0; v < mesh.n_vertices(); ++v)
      if (mesh.vertex_kinds[v] == VertexKind::Corner) corners.push_back(v + 1);
    for (const char* kw : {"Corners", "RequiredVertices"}) {
      out << '\n' << kw << '\n' << corners.size() << '\n';
      for (const int c : corners) out << c << '\n';
    }
    out << "\nEnd\n";
  });
}

VertexField read_medit_sol(const std::string& path) {
  detail::TokenReader in(path);
  int dim = 0;
  read_header(in, dim);
  VertexField field;
  bool found = false;
  while (!in.done()) {
    const int line = in.line();
    const std::string kw = lower(in.next("keyword"));
    if (kw == "end") break;
    COADAPT_CHECK(kw == "solatvertices", path, ":", line,
                  ": expected 'SolAtVertices', found '", kw, "'");
    COADAPT_CHECK(!found, path, ":", line, ": more than one 'SolAtVertices' section");
    found = true;
    const int n = static_cast<int>(in.next_int_in("vertex count", 1, 200000000));
    const int n_fields = static_cast<int>(in.next_int_in("number of solutions", 1, 1));
    (void)n_fields;
    const int type_line = in.line();
    field.type = static_cast<int>(in.next_int("solution type"));
    COADAPT_CHECK(field.type == 1 || field.type == 3, path, ":", type_line, ": solution type ",
                  field.type, " is not supported (1 scalar or 3 symmetric tensor)");
    field.values.resize(static_cast<std::size_t>(n) * field.width());
    for (auto& v : field.values) v = in.next_double("solution value");
  }
  COADAPT_CHECK(found, path, ": no 'SolAtVertices' section");
  return field;
}

void write_medit_sol(const VertexField& field, const std::string& path) {
  COADAPT_CHECK(field.type == 1 || field.type == 3, path, ": solution type ", field.type,
                " is not supported");
  write_file_atomically(path, [&](std::ostream& out) {
    out << "MeshVersionFormatted 2\n\nDimension 2\n\nSolAtVertices\n" << field.n_vertices()
        << "\n1 " << field.type << "\n";
    const int w = field.width();
    for (int v = 0; v < field.n_vertices(); ++v) {
      for (int k = 0; k < w; ++k) {
        if (k) out << ' ';
        put_double(out, field.values[static_cast<std::size_t>(v) * w + k]);
      }
      out << '\n';
    }
    out << "\nEnd\n";
  });
}

}  // namespace coadapt
