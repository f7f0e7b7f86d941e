#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "mesh_file_helpers.hpp"
#include "token_reader.hpp"

namespace coadapt {

void write_path_atomically(const std::string& path,
                           const std::function<void(const std::string&)>& writer,
                           const std::string& suffix) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  if (target.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(target.parent_path(), ec);
    COADAPT_CHECK(!ec, path, ": cannot create directory ", target.parent_path().string(), ": ",
                  ec.message());
  }
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + suffix;
  try {
    writer(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw InputError(detail::concat(path, ": cannot rename the temporary file: ", ec.message()));
  }
}

void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& writer) {
  write_path_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    COADAPT_CHECK(out.good(), path, ": cannot open for writing");
    writer(out);
    out.flush();
    bool ok = out.good();
    out.close();
    ok = ok && !out.fail();
    COADAPT_CHECK(ok, path, ": write failed (disk full or not writable?)");
  });
}

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

/// Reads the common header: `MeshVersionFormatted v` and `Dimension d`.
int read_header(detail::TokenReader& in) {
  int dimension = 0;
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
  return dimension;
}

/// Everything a medit mesh file holds, before it becomes a `Mesh` or a `VolumeMesh`.
struct RawMedit {
  int dimension = 0;
  std::vector<Point3> points;
  std::vector<int> vertex_refs;
  bool has_edges = false;
  std::vector<std::array<int, 2>> edges;
  std::vector<int> edge_refs;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> triangle_refs;
  std::vector<std::array<int, 4>> tetrahedra;
  std::vector<int> tetrahedron_refs;
  std::vector<int> required;
  bool has_corners = false;  ///< a Corners or RequiredVertices section (even empty)
};

RawMedit read_raw_medit(const std::string& path) {
  detail::TokenReader in(path);
  RawMedit raw;
  raw.dimension = read_header(in);
  const int dim = raw.dimension;
  bool ended = false;
  while (!in.done() && !ended) {
    const int line = in.line();
    const std::string kw = lower(in.next("keyword"));
    // A section's count, bounded by the data left in the file (so that a
    // corrupt count fails here instead of allocating).
    const auto count = [&](const char* what, int tokens_each) {
      const int n = static_cast<int>(in.next_int_in(what, 0, 200000000));
      COADAPT_CHECK(static_cast<std::size_t>(n) * tokens_each <= in.remaining(), path, ":", line,
                    ": '", kw, "' announces ", n, " entries but the file ends before them");
      return n;
    };
    const auto index = [&](const char* what) {
      const long long nv = static_cast<long long>(raw.points.size());
      COADAPT_CHECK(nv > 0, in.where(), "'", kw, "' before 'Vertices'");
      return static_cast<int>(in.next_int_in(what, 1, nv)) - 1;
    };
    if (kw == "vertices") {
      COADAPT_CHECK(raw.points.empty(), path, ":", line, ": second 'Vertices' section");
      const int n = count("vertex count", dim + 1);
      raw.points.assign(n, Point3{0, 0, 0});
      raw.vertex_refs.resize(n);
      static const char* names[3] = {"vertex x", "vertex y", "vertex z"};
      for (int i = 0; i < n; ++i) {
        for (int c = 0; c < dim; ++c) raw.points[i][c] = in.next_double(names[c]);
        raw.vertex_refs[i] = in.next_int32("vertex reference");
      }
    } else if (kw == "edges") {
      raw.has_edges = true;
      const int n = count("edge count", 3);
      for (int i = 0; i < n; ++i) {
        const int a = index("edge vertex");
        const int b = index("edge vertex");
        raw.edges.push_back({a, b});
        raw.edge_refs.push_back(in.next_int32("edge reference"));
      }
    } else if (kw == "triangles") {
      const int n = count("triangle count", 4);
      for (int i = 0; i < n; ++i) {
        std::array<int, 3> t{};
        for (auto& v : t) v = index("triangle vertex");
        raw.triangles.push_back(t);
        raw.triangle_refs.push_back(in.next_int32("triangle reference"));
      }
    } else if (kw == "tetrahedra") {
      COADAPT_CHECK(dim == 3, path, ":", line, ": 'Tetrahedra' in a Dimension 2 file");
      const int n = count("tetrahedron count", 5);
      for (int i = 0; i < n; ++i) {
        std::array<int, 4> t{};
        for (auto& v : t) v = index("tetrahedron vertex");
        raw.tetrahedra.push_back(t);
        raw.tetrahedron_refs.push_back(in.next_int32("tetrahedron reference"));
      }
    } else if (kw == "corners" || kw == "requiredvertices") {
      raw.has_corners = true;
      const int n = count("vertex count", 1);
      for (int i = 0; i < n; ++i) raw.required.push_back(index("vertex"));
    } else if (kw == "ridges" || kw == "requirededges" || kw == "requiredtriangles" ||
               kw == "requiredtetrahedra") {
      // Indices into the element lists: MMG's feature flags, not geometry.
      const int n = count("entry count", 1);
      for (int i = 0; i < n; ++i) in.next_int("element index");
    } else if (kw == "normals" || kw == "tangents") {
      const int n = count("vector count", dim);
      for (int i = 0; i < n * dim; ++i) in.next_double("vector component");
    } else if (kw == "normalatvertices" || kw == "tangentatvertices") {
      const int n = count("entry count", 2);
      for (int i = 0; i < 2 * n; ++i) in.next_int("index");
    } else if (kw == "identifier" || kw == "geometry") {
      // FreeFem/BAMG: a quoted string (a name or the geometry file), skipped.
      std::string t = in.next("quoted string");
      COADAPT_CHECK(!t.empty() && t.front() == '"', path, ":", line, ": '", kw,
                    "' expects a quoted string, found '", t, "'");
      while (t.size() < 2 || t.back() != '"') t = in.next("the closing quote");
    } else if (kw == "subdomainfrommesh" || kw == "subdomainfromgeom" ||
               kw == "vertexongeometricvertex" || kw == "edgeongeometricedge" ||
               kw == "vertexongeometricedge") {
      // FreeFem/BAMG's links to its geometry: not needed, skipped.
      const int per = kw.rfind("subdomain", 0) == 0 ? 4 : (kw == "vertexongeometricedge" ? 3 : 2);
      const int n = count("entry count", per);
      for (int i = 0; i < n * per; ++i) in.next("entry");
    } else if (kw == "end") {
      ended = true;
    } else if (kw == "quadrilaterals" || kw == "hexahedra" || kw == "prisms") {
      throw InputError(
          detail::concat(path, ":", line, ": '", kw,
                         "' elements are not supported (triangles and tetrahedra only)"));
    } else {
      throw InputError(detail::concat(path, ":", line, ": unknown medit keyword '", kw, "'"));
    }
  }
  COADAPT_CHECK(!raw.points.empty(), path, ": no vertices ('Vertices' section missing or empty)");
  std::sort(raw.required.begin(), raw.required.end());
  raw.required.erase(std::unique(raw.required.begin(), raw.required.end()), raw.required.end());
  return raw;
}

}  // namespace

namespace detail {

void put_double(std::ostream& out, double v) {
  // The shortest text that reads back as v (to_chars), three times faster than %.17g.
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.write(buf, r.ptr - buf);
}

void derive_boundary_edges(Mesh& mesh, int marker) {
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
      mesh.edge_markers.push_back(marker);
    }
    i = j;
  }
}

void finish_planar_mesh(Mesh& mesh, const std::vector<int>& required, bool has_edges,
                        double ridge_angle, const std::string& what) {
  COADAPT_CHECK(ridge_angle >= 0 && ridge_angle <= 180,
                "ridge angle must lie in [0, 180] degrees, got ", ridge_angle);
  for (const auto& t : mesh.triangles)
    for (const int v : t)
      COADAPT_CHECK(v >= 0 && v < mesh.n_vertices(), what, ": triangle vertex ", v, " outside [0, ",
                    mesh.n_vertices(), ")");
  // A wholly clockwise mesh (another tool's convention) is reoriented.
  const bool all_cw =
      !mesh.triangles.empty() &&
      std::all_of(mesh.triangles.begin(), mesh.triangles.end(), [&](const auto& t) {
        return orient2d(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]]) < 0;
      });
  if (all_cw)
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  if (!has_edges) derive_boundary_edges(mesh, 1);
  for (const int v : required)
    COADAPT_CHECK(v >= 0 && v < mesh.n_vertices(), what, ": required vertex ", v, " outside [0, ",
                  mesh.n_vertices(), ")");
  mesh.classify_vertices(required, ridge_angle);
}

void reorient_if_all_negative(VolumeMesh& mesh) {
  const int nv = mesh.n_vertices();
  const auto in_range = [&](const std::array<int, 4>& k) {
    return std::all_of(k.begin(), k.end(), [&](int v) { return v >= 0 && v < nv; });
  };
  const bool all_negative =
      !mesh.tetrahedra.empty() &&
      std::all_of(mesh.tetrahedra.begin(), mesh.tetrahedra.end(), [&](const auto& k) {
        return in_range(k) && orient3d(mesh.points[k[0]], mesh.points[k[1]], mesh.points[k[2]],
                                       mesh.points[k[3]]) < 0;
      });
  if (all_negative)
    for (auto& k : mesh.tetrahedra) std::swap(k[2], k[3]);
}

}  // namespace detail

int medit_dimension(const std::string& path) {
  detail::TokenReader in(path);
  return read_header(in);
}

Mesh read_medit_mesh(const std::string& path, double ridge_angle) {
  RawMedit raw = read_raw_medit(path);
  COADAPT_CHECK(raw.tetrahedra.empty(), path, ": a 3D mesh with ", raw.tetrahedra.size(),
                " tetrahedra; this command needs a 2D triangle mesh");
  Mesh mesh;
  mesh.points.resize(raw.points.size());
  for (std::size_t v = 0; v < raw.points.size(); ++v) {
    // Gmsh writes 2D meshes with Dimension 3 and z = 0.
    COADAPT_CHECK(raw.points[v][2] == 0, path, ": vertex ", v + 1, " has z = ", raw.points[v][2],
                  "; a 2D mesh must lie in the plane z = 0");
    mesh.points[v] = {raw.points[v][0], raw.points[v][1]};
  }
  COADAPT_CHECK(!raw.triangles.empty(), path, ": no 'Triangles' section");
  mesh.triangles = std::move(raw.triangles);
  mesh.triangle_regions = std::move(raw.triangle_refs);
  mesh.edges = std::move(raw.edges);
  mesh.edge_markers = std::move(raw.edge_refs);
  // Declared corners are the corners (with the points where markers meet):
  // the angle test only classifies files that declare none.
  detail::finish_planar_mesh(mesh, raw.required, raw.has_edges, raw.has_corners ? 180 : ridge_angle,
                             path);
  // A corner joins several markers: keep the one the file gives when it is one of them.
  for (int e = 0; e < mesh.n_edges(); ++e)
    for (const int v : mesh.edges[e])
      if (mesh.vertex_kinds[v] == VertexKind::Corner && raw.vertex_refs[v] == mesh.edge_markers[e])
        mesh.vertex_markers[v] = raw.vertex_refs[v];
  mesh.validate(path);
  return mesh;
}

VolumeMesh read_medit_volume_mesh(const std::string& path) {
  RawMedit raw = read_raw_medit(path);
  COADAPT_CHECK(raw.dimension == 3, path, ": a Dimension 2 file; read it as a 2D mesh");
  VolumeMesh mesh;
  mesh.points = std::move(raw.points);
  mesh.vertex_refs = std::move(raw.vertex_refs);
  mesh.tetrahedra = std::move(raw.tetrahedra);
  mesh.tetrahedron_regions = std::move(raw.tetrahedron_refs);
  mesh.triangles = std::move(raw.triangles);
  mesh.triangle_markers = std::move(raw.triangle_refs);
  mesh.edges = std::move(raw.edges);
  mesh.edge_markers = std::move(raw.edge_refs);
  mesh.corners = std::move(raw.required);
  detail::reorient_if_all_negative(mesh);
  mesh.validate(path);
  return mesh;
}

namespace {

void write_corners(std::ostream& out, const std::vector<int>& corners) {
  for (const char* kw : {"Corners", "RequiredVertices"}) {
    out << '\n' << kw << '\n' << corners.size() << '\n';
    for (const int c : corners) out << c + 1 << '\n';
  }
}

}  // namespace

void write_medit_mesh(const Mesh& mesh, const std::string& path) {
  using detail::put_double;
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
      if (mesh.vertex_kinds[v] == VertexKind::Corner) corners.push_back(v);
    write_corners(out, corners);
    out << "\nEnd\n";
  });
}

void write_medit_volume_mesh(const VolumeMesh& mesh, const std::string& path) {
  using detail::put_double;
  mesh.validate(path);
  write_file_atomically(path, [&](std::ostream& out) {
    out << "MeshVersionFormatted 2\n\nDimension 3\n\nVertices\n" << mesh.n_vertices() << "\n";
    for (int v = 0; v < mesh.n_vertices(); ++v) {
      for (int c = 0; c < 3; ++c) put_double(out, mesh.points[v][c]), out << ' ';
      out << mesh.vertex_refs[v] << '\n';
    }
    if (!mesh.edges.empty()) {
      out << "\nEdges\n" << mesh.edges.size() << "\n";
      for (std::size_t e = 0; e < mesh.edges.size(); ++e)
        out << mesh.edges[e][0] + 1 << ' ' << mesh.edges[e][1] + 1 << ' ' << mesh.edge_markers[e]
            << '\n';
    }
    if (!mesh.triangles.empty()) {
      out << "\nTriangles\n" << mesh.n_triangles() << "\n";
      for (int t = 0; t < mesh.n_triangles(); ++t) {
        for (const int v : mesh.triangles[t]) out << v + 1 << ' ';
        out << mesh.triangle_markers[t] << '\n';
      }
    }
    if (!mesh.tetrahedra.empty()) {
      out << "\nTetrahedra\n" << mesh.n_tetrahedra() << "\n";
      for (int t = 0; t < mesh.n_tetrahedra(); ++t) {
        for (const int v : mesh.tetrahedra[t]) out << v + 1 << ' ';
        out << mesh.tetrahedron_regions[t] << '\n';
      }
    }
    write_corners(out, mesh.corners);
    out << "\nEnd\n";
  });
}

VertexField read_medit_sol(const std::string& path) {
  detail::TokenReader in(path);
  VertexField field;
  field.dimension = read_header(in);
  bool found = false;
  while (!in.done()) {
    const int line = in.line();
    const std::string kw = lower(in.next("keyword"));
    if (kw == "end") break;
    COADAPT_CHECK(kw == "solatvertices", path, ":", line, ": expected 'SolAtVertices', found '", kw,
                  "'");
    COADAPT_CHECK(!found, path, ":", line, ": more than one 'SolAtVertices' section");
    found = true;
    const int n = static_cast<int>(in.next_int_in("vertex count", 1, 200000000));
    in.next_int_in("number of solutions", 1, 1);
    const int type_line = in.line();
    field.type = in.next_int32("solution type");
    COADAPT_CHECK(field.type == 1 || field.type == 3, path, ":", type_line, ": solution type ",
                  field.type, " is not supported (1 scalar or 3 symmetric tensor)");
    const int w = field.width();
    COADAPT_CHECK(static_cast<std::size_t>(n) * w <= in.remaining(), path, ":", line,
                  ": 'SolAtVertices' announces ", n, " vertices of ", w,
                  " values but the file ends before them");
    field.values.resize(static_cast<std::size_t>(n) * w);
    for (int v = 0; v < n; ++v) {
      const int value_line = in.line();
      try {
        for (int k = 0; k < w; ++k)
          field.values[static_cast<std::size_t>(v) * w + k] = in.next_double("solution value");
      } catch (const InputError& e) {
        // Name the vertex (1-based, as in the file) after the location.
        std::string m = e.what();
        const std::string loc = detail::concat(path, ":", value_line, ": ");
        if (m.rfind(loc, 0) == 0)
          m = loc + detail::concat("vertex ", v + 1, ": ") + m.substr(loc.size());
        throw InputError(m);
      }
    }
    // medit stores a 3D tensor as m11 m12 m22 m13 m23 m33; MMG (and coadapt)
    // keep it as m11 m12 m13 m22 m23 m33 in memory.
    if (w == 6)
      for (int v = 0; v < n; ++v) std::swap(field.values[6 * v + 2], field.values[6 * v + 3]);
  }
  COADAPT_CHECK(found, path, ": no 'SolAtVertices' section");
  return field;
}

void write_medit_sol(const VertexField& field, const std::string& path) {
  COADAPT_CHECK(field.type == 1 || field.type == 3, path, ": solution type ", field.type,
                " is not supported");
  COADAPT_CHECK(field.dimension == 2 || field.dimension == 3, path, ": dimension ", field.dimension,
                " is not 2 or 3");
  COADAPT_CHECK(field.values.size() % field.width() == 0, path, ": ", field.values.size(),
                " values are not a whole number of ", field.width(), "-value entries");
  write_file_atomically(path, [&](std::ostream& out) {
    out << "MeshVersionFormatted 2\n\nDimension " << field.dimension << "\n\nSolAtVertices\n"
        << field.n_vertices() << "\n1 " << field.type << "\n";
    const int w = field.width();
    static constexpr int file_order_6[6] = {0, 1, 3, 2, 4, 5};
    for (int v = 0; v < field.n_vertices(); ++v) {
      for (int k = 0; k < w; ++k) {
        if (k) out << ' ';
        const int j = w == 6 ? file_order_6[k] : k;
        detail::put_double(out, field.values[static_cast<std::size_t>(v) * w + j]);
      }
      out << '\n';
    }
    out << "\nEnd\n";
  });
}

}  // namespace coadapt
