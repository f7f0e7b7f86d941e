// Closed surfaces for the tetrahedral mesher: the three file formats surface
// meshes come in (medit, STL, OFF) and the checks that a surface bounds a
// volume, each failure naming the triangles and vertices at fault.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/tetmesh.hpp"
#include "token_reader.hpp"

namespace coadapt {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

/// Merges exactly coincident corners (STL stores every triangle's own).
class PointMerger {
 public:
  explicit PointMerger(Surface& s) : s_(s) {}
  int operator()(const Point3& p) {
    const auto [it, inserted] = index_.emplace(p, static_cast<int>(s_.points.size()));
    if (inserted) s_.points.push_back(p);
    return it->second;
  }

 private:
  Surface& s_;
  std::map<Point3, int> index_;
};

Surface read_stl(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  COADAPT_CHECK(in.good(), path, ": cannot open file for reading");
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Surface s;
  PointMerger merge(s);
  // Binary when the size matches the count in the header: ASCII files may
  // also begin with "solid".
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    if (data.size() == 84 + 50ull * n) {
      for (std::uint32_t t = 0; t < n; ++t) {
        const char* rec = data.data() + 84 + 50ull * t + 12;
        std::array<int, 3> tri{};
        for (int k = 0; k < 3; ++k) {
          float xyz[3];
          std::memcpy(xyz, rec + 12 * k, 12);
          const Point3 p{xyz[0], xyz[1], xyz[2]};
          COADAPT_CHECK(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]), path,
                        ": binary facet ", t, " has a non-finite coordinate");
          tri[k] = merge(p);
        }
        s.triangles.push_back(tri);
        s.refs.push_back(1);
      }
      COADAPT_CHECK(!s.triangles.empty(), path, ": binary STL with no facets");
      return s;
    }
  }
  detail::TokenReader r(path);
  COADAPT_CHECK(!r.done() && r.peek() == "solid", path,
                ": neither a binary STL (size does not match its facet count) nor ASCII ('solid')");
  r.next("solid");
  while (!r.done()) {
    const int line = r.line();
    const std::string w = r.next("facet or endsolid");
    if (w == "endsolid") {
      r.skip_line(line);
      if (!r.done() && r.peek() == "solid") {  // several solids in one file
        r.next("solid");
        r.skip_line(r.line());
      }
      continue;
    }
    if (w != "facet") {
      // The name after "solid" (its line) is free text.
      COADAPT_CHECK(s.triangles.empty() && line == 1, path, ":", line,
                    ": expected 'facet', found '", w, "'");
      continue;
    }
    COADAPT_CHECK(r.next("normal") == "normal", r.where(), "expected 'normal'");
    for (int k = 0; k < 3; ++k) r.next_double("normal component");
    COADAPT_CHECK(r.next("outer") == "outer" && r.next("loop") == "loop", r.where(),
                  "expected 'outer loop'");
    std::array<int, 3> tri{};
    for (int k = 0; k < 3; ++k) {
      COADAPT_CHECK(r.next("vertex") == "vertex", r.where(),
                    "expected 'vertex' (facets must be triangles)");
      Point3 p;
      for (double& c : p) c = r.next_double("vertex coordinate");
      tri[k] = merge(p);
    }
    COADAPT_CHECK(r.next("endloop") == "endloop", r.where(), "expected 'endloop'");
    COADAPT_CHECK(r.next("endfacet") == "endfacet", r.where(), "expected 'endfacet'");
    s.triangles.push_back(tri);
    s.refs.push_back(1);
  }
  COADAPT_CHECK(!s.triangles.empty(), path, ": ASCII STL with no facets");
  return s;
}

Surface read_off(const std::string& path) {
  detail::TokenReader r(path);
  COADAPT_CHECK(!r.done(), path, ": empty file");
  const std::string head = r.next("OFF");
  COADAPT_CHECK(head == "OFF", path, ":1: expected 'OFF', found '", head, "'");
  const long long nv = r.next_int_in("vertex count", 1, 1LL << 31);
  const long long nf = r.next_int_in("face count", 1, 1LL << 31);
  r.next_int("edge count");
  COADAPT_CHECK(static_cast<std::size_t>(3 * nv) <= r.remaining(), path,
                ": the vertex count exceeds the file's contents");
  Surface s;
  s.points.resize(nv);
  for (auto& p : s.points)
    for (double& c : p) c = r.next_double("vertex coordinate");
  for (long long f = 0; f < nf; ++f) {
    const int line = r.line();
    const long long k = r.next_int_in("polygon size", 3, 1 << 20);
    std::vector<int> poly(k);
    for (int& v : poly) v = static_cast<int>(r.next_int_in("vertex index", 0, nv - 1));
    r.skip_line(line);  // optional colour
    for (long long i = 1; i + 1 < k; ++i) {
      s.triangles.push_back({poly[0], poly[i], poly[i + 1]});
      s.refs.push_back(1);
    }
  }
  return s;
}

std::string tri_str(const Surface& s, int t) {
  const auto& v = s.triangles[t];
  return detail::concat("triangle ", t, " (vertices ", v[0], ", ", v[1], ", ", v[2], ")");
}

}  // namespace

Surface read_surface(const std::string& path) {
  const std::string ext = lower_extension(path);
  Surface s;
  if (ext == ".stl") {
    s = read_stl(path);
  } else if (ext == ".off") {
    s = read_off(path);
  } else if (ext == ".mesh") {
    const VolumeMesh m = read_medit_volume_mesh(path);
    COADAPT_CHECK(!m.triangles.empty(), path, ": no Triangles (a surface to mesh is needed)");
    // The surface only: vertices of the triangles, renumbered.
    std::vector<int> id(m.points.size(), -1);
    for (const auto& t : m.triangles) {
      std::array<int, 3> n{};
      for (int k = 0; k < 3; ++k) {
        if (id[t[k]] < 0) {
          id[t[k]] = static_cast<int>(s.points.size());
          s.points.push_back(m.points[t[k]]);
        }
        n[k] = id[t[k]];
      }
      s.triangles.push_back(n);
    }
    s.refs = m.triangle_markers;
  } else {
    throw InputError(
        detail::concat(path, ": unknown surface format '", ext, "' (.mesh, .stl or .off)"));
  }
  return s;
}

void write_surface(const Surface& s, const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".mesh") {
    VolumeMesh m;
    m.points = s.points;
    m.vertex_refs.assign(s.points.size(), 0);
    m.triangles = s.triangles;
    m.triangle_markers = s.refs;
    write_medit_volume_mesh(m, path);
    return;
  }
  COADAPT_CHECK(ext == ".off" || ext == ".stl", path, ": unknown surface format '", ext,
                "' (.mesh, .stl or .off)");
  write_file_atomically(path, [&](std::ostream& o) {
    o.precision(17);
    if (ext == ".off") {
      o << "OFF\n" << s.points.size() << ' ' << s.triangles.size() << " 0\n";
      for (const auto& p : s.points) o << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
      for (const auto& t : s.triangles) o << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
      return;
    }
    o << "solid coadapt\n";
    for (const auto& t : s.triangles) {
      const Point3 &a = s.points[t[0]], &b = s.points[t[1]], &c = s.points[t[2]];
      const Point3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]},
          v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      Point3 n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (l > 0)
        for (double& x : n) x /= l;
      o << "facet normal " << n[0] << ' ' << n[1] << ' ' << n[2] << "\n outer loop\n";
      for (const Point3* p : {&a, &b, &c})
        o << "  vertex " << (*p)[0] << ' ' << (*p)[1] << ' ' << (*p)[2] << '\n';
      o << " endloop\nendfacet\n";
    }
    o << "endsolid coadapt\n";
  });
}

void check_surface(const Surface& s, const std::string& what) {
  const int nv = static_cast<int>(s.points.size());
  const int nt = static_cast<int>(s.triangles.size());
  COADAPT_CHECK(nt >= 4, what, ": ", nt, " triangles cannot bound a volume");
  COADAPT_CHECK(s.refs.size() == s.triangles.size(), what, ": ", s.refs.size(), " references for ",
                nt, " triangles");
  for (int v = 0; v < nv; ++v)
    for (const double c : s.points[v])
      COADAPT_CHECK(std::isfinite(c), what, ": vertex ", v, " has a non-finite coordinate");
  {
    std::vector<int> order(nv);
    for (int v = 0; v < nv; ++v) order[v] = v;
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return s.points[a] < s.points[b] || (s.points[a] == s.points[b] && a < b);
    });
    for (int i = 1; i < nv; ++i)
      COADAPT_CHECK(s.points[order[i]] != s.points[order[i - 1]], what, ": vertices ", order[i - 1],
                    " and ", order[i], " are at the same point (", s.points[order[i]][0], ", ",
                    s.points[order[i]][1], ", ", s.points[order[i]][2], ")");
  }
  std::vector<char> used(nv, 0);
  for (int t = 0; t < nt; ++t) {
    const auto& v = s.triangles[t];
    for (const int x : v) {
      COADAPT_CHECK(x >= 0 && x < nv, what, ": triangle ", t, " references vertex ", x,
                    " outside [0, ", nv, ")");
      used[x] = 1;
    }
    COADAPT_CHECK(v[0] != v[1] && v[1] != v[2] && v[0] != v[2], what, ": ", tri_str(s, t),
                  " repeats a vertex");
    COADAPT_CHECK(!collinear3d(s.points[v[0]], s.points[v[1]], s.points[v[2]]), what, ": ",
                  tri_str(s, t), " is degenerate (its corners are collinear)");
  }
  // Edge use: exactly two triangles each.
  std::map<std::pair<int, int>, std::vector<int>> edge_tris;
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = s.triangles[t][k], b = s.triangles[t][(k + 1) % 3];
      edge_tris[{std::min(a, b), std::max(a, b)}].push_back(t);
    }
  for (const auto& [e, ts] : edge_tris) {
    COADAPT_CHECK(ts.size() != 1, what, ": the surface is not closed: edge (", e.first, ", ",
                  e.second, ") belongs to ", tri_str(s, ts[0]), " only");
    COADAPT_CHECK(ts.size() == 2, what, ": the surface is not manifold: edge (", e.first, ", ",
                  e.second, ") is shared by ", ts.size(), " triangles (", ts[0], ", ", ts[1], ", ",
                  ts[2], ", ...)");
  }
  // Vertex manifoldness: the triangles around a vertex form one fan.
  {
    std::vector<std::vector<int>> vt(nv);
    for (int t = 0; t < nt; ++t)
      for (const int x : s.triangles[t]) vt[x].push_back(t);
    for (int v = 0; v < nv; ++v) {
      if (vt[v].empty()) continue;
      // Walk the fan through shared edges at v.
      std::vector<char> seen(vt[v].size(), 0);
      std::vector<int> stack{0};
      seen[0] = 1;
      std::size_t reached = 1;
      while (!stack.empty()) {
        const int i = stack.back();
        stack.pop_back();
        const auto& ti = s.triangles[vt[v][i]];
        for (std::size_t j = 0; j < vt[v].size(); ++j) {
          if (seen[j]) continue;
          const auto& tj = s.triangles[vt[v][j]];
          int shared = 0;
          for (const int a : ti)
            for (const int b : tj) shared += (a == b);
          if (shared >= 2) {
            seen[j] = 1;
            ++reached;
            stack.push_back(static_cast<int>(j));
          }
        }
      }
      COADAPT_CHECK(reached == vt[v].size(), what, ": the surface is not manifold at vertex ", v,
                    " (its triangles form more than one fan)");
    }
  }
  // Self-intersection (exact): CGAL's test on the surface as a polygon mesh.
  std::vector<K::Point_3> pts(nv);
  for (int v = 0; v < nv; ++v) pts[v] = K::Point_3(s.points[v][0], s.points[v][1], s.points[v][2]);
  std::vector<std::vector<std::size_t>> polys(nt);
  for (int t = 0; t < nt; ++t)
    polys[t] = {static_cast<std::size_t>(s.triangles[t][0]),
                static_cast<std::size_t>(s.triangles[t][1]),
                static_cast<std::size_t>(s.triangles[t][2])};
  namespace PMP = CGAL::Polygon_mesh_processing;
  PMP::orient_polygon_soup(pts, polys);
  CGAL::Surface_mesh<K::Point_3> sm;
  PMP::polygon_soup_to_polygon_mesh(pts, polys, sm);
  std::vector<std::pair<CGAL::Surface_mesh<K::Point_3>::Face_index,
                        CGAL::Surface_mesh<K::Point_3>::Face_index>>
      pairs;
  PMP::self_intersections(sm, std::back_inserter(pairs));
  if (!pairs.empty()) {
    // Name the input triangles by their corners.
    auto corners = [&](CGAL::Surface_mesh<K::Point_3>::Face_index f) {
      std::string out;
      for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
        const auto& p = sm.point(v);
        out += detail::concat(out.empty() ? "" : " ", "(", p.x(), ", ", p.y(), ", ", p.z(), ")");
      }
      return out;
    };
    throw InputError(detail::concat(what, ": the surface intersects itself: ", pairs.size(),
                                    " triangle pairs cross, e.g. the triangle ",
                                    corners(pairs[0].first), " and the triangle ",
                                    corners(pairs[0].second)));
  }
}

}  // namespace coadapt
