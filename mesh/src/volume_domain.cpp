// 3D domains of problem files, their initial meshes and regular refinement.
#include "coadapt/mesh/volume_domain.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <unordered_map>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/expression.hpp"
#include "coadapt/mesh/io.hpp"

namespace coadapt {

namespace {

bool ends_with(const std::string& s, const char* suffix) {
  const std::string x(suffix);
  return s.size() >= x.size() && s.compare(s.size() - x.size(), x.size(), x) == 0;
}

/// `name(args)` → name and the numbers (none without parentheses).
struct Call {
  std::string name;
  std::string inner;
  bool has_arguments = false;
};
Call parse_call(const std::string& spec) {
  Call c;
  const auto open = spec.find('(');
  c.name = detail::trim(spec.substr(0, open));
  if (open != std::string::npos) {
    COADAPT_CHECK(spec.back() == ')', "domain '", spec, "': missing ')'");
    c.inner = spec.substr(open + 1, spec.size() - open - 2);
    c.has_arguments = true;
  }
  return c;
}

std::string resolve(const std::string& spec, const std::string& base_dir) {
  std::filesystem::path p(spec);
  if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
  return p.string();
}

std::array<double, 6> box_of(const std::string& spec, const Call& c) {
  const auto a = c.has_arguments ? detail::domain_arguments(spec, c.inner, 6)
                                 : std::vector<double>{0, 1, 0, 1, 0, 1};
  for (int i = 0; i < 3; ++i)
    COADAPT_CHECK(a[2 * i] < a[2 * i + 1], "domain '", spec, "': ", "xyz"[i], "0 = ", a[2 * i],
                  " must be below ", "xyz"[i], "1 = ", a[2 * i + 1]);
  return {a[0], a[1], a[2], a[3], a[4], a[5]};
}

BoundarySphere ball_of(const std::string& spec, const Call& c) {
  const auto a = detail::domain_arguments(spec, c.inner, 4);
  COADAPT_CHECK(a[3] > 0, "domain '", spec, "': the radius ", a[3], " must be > 0");
  return {{a[0], a[1], a[2]}, a[3], 1};
}

Point3 mid(const Point3& a, const Point3& b) {
  return {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])};
}
double dist2(const Point3& a, const Point3& b) {
  return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
         (a[2] - b[2]) * (a[2] - b[2]);
}
Point3 onto(const BoundarySphere& s, const Point3& p) {
  const double r = std::sqrt(dist2(p, s.centre));
  if (r == 0) return p;
  const double f = s.radius / r;
  return {s.centre[0] + f * (p[0] - s.centre[0]), s.centre[1] + f * (p[1] - s.centre[1]),
          s.centre[2] + f * (p[2] - s.centre[2])};
}

/// Appends tetrahedron (a, b, c, d), reordered to positive orientation (exact).
void push_positive(VolumeMesh& m, std::array<int, 4> t, int region) {
  const int o = orient3d(m.points[t[0]], m.points[t[1]], m.points[t[2]], m.points[t[3]]);
  COADAPT_VERIFY(o != 0, "degenerate tetrahedron in a regular subdivision");
  if (o < 0) std::swap(t[2], t[3]);
  m.tetrahedra.push_back(t);
  m.tetrahedron_regions.push_back(region);
}

/// Moves the vertices of `marker`'s boundary faces onto the sphere, one at a
/// time and only where every tetrahedron around stays positive (exact): a
/// mesher's facet points lie inside the sphere by O(h²).
void project_boundary(VolumeMesh& m, const BoundarySphere& s) {
  std::vector<char> on(m.n_vertices(), 0);
  for (int f = 0; f < m.n_triangles(); ++f)
    if (m.triangle_markers[f] == s.marker)
      for (const int v : m.triangles[f]) on[v] = 1;
  std::vector<std::vector<int>> around(m.n_vertices());
  for (int t = 0; t < m.n_tetrahedra(); ++t)
    for (const int v : m.tetrahedra[t])
      if (on[v]) around[v].push_back(t);
  for (int v = 0; v < m.n_vertices(); ++v) {
    if (!on[v]) continue;
    const Point3 old = m.points[v];
    m.points[v] = onto(s, old);
    for (const int t : around[v]) {
      const auto& T = m.tetrahedra[t];
      if (orient3d(m.points[T[0]], m.points[T[1]], m.points[T[2]], m.points[T[3]]) <= 0) {
        m.points[v] = old;
        break;
      }
    }
  }
}

}  // namespace

bool is_volume_domain(const std::string& spec_in, const std::string& base_dir) {
  const std::string spec = detail::trim(spec_in);
  if (ends_with(spec, ".off") || ends_with(spec, ".stl")) return true;
  if (ends_with(spec, ".mesh") || ends_with(spec, ".msh")) {
    const std::string path = resolve(spec, base_dir);
    if (!std::filesystem::is_regular_file(path)) return false;  // reported where it is read
    return mesh_file_dimension(path) == 3;
  }
  const std::string name = parse_call(spec).name;
  return name == "box" || name == "ball";
}

std::optional<BoundarySphere> boundary_sphere(const std::string& spec_in) {
  const std::string spec = detail::trim(spec_in);
  const Call c = parse_call(spec);
  if (c.name != "ball") return std::nullopt;
  return ball_of(spec, c);
}

void check_volume_domain(const std::string& spec_in, const std::string& base_dir) {
  const std::string spec = detail::trim(spec_in);
  const Call c = parse_call(spec);
  if (c.name == "box") {
    box_of(spec, c);
  } else if (c.name == "ball") {
    ball_of(spec, c);
  } else {
    const std::string path = resolve(spec, base_dir);
    COADAPT_CHECK(std::filesystem::is_regular_file(path), "domain '", spec, "': ", path,
                  ": no such file");
  }
}

VolumeMesh structured_box(int nx, int ny, int nz, const std::array<double, 6>& box) {
  COADAPT_CHECK(nx >= 1 && ny >= 1 && nz >= 1, "structured_box: ", nx, " x ", ny, " x ", nz,
                " cubes");
  VolumeMesh m;
  auto id = [&](int i, int j, int k) { return (k * (ny + 1) + j) * (nx + 1) + i; };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.points.push_back({box[0] + (box[1] - box[0]) * i / nx,
                            box[2] + (box[3] - box[2]) * j / ny,
                            box[4] + (box[5] - box[4]) * k / nz});
  m.vertex_refs.assign(m.points.size(), 0);
  // Kuhn: one tetrahedron per path from the cube's corner (0,0,0) to (1,1,1)
  // along the axes in each of the 6 orders; neighbouring cubes cut their
  // shared face along the same diagonal.
  const int order[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (const auto& o : order) {
          int c[3] = {i, j, k};
          std::array<int, 4> t{};
          t[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[o[s]];
            t[s + 1] = id(c[0], c[1], c[2]);
          }
          push_positive(m, t, 0);
        }
  // Boundary faces: a face of a cube on the box's side, with the side's marker.
  for (const auto& t : m.tetrahedra)
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> tri{t[(f + 1) % 4], t[(f + 2) % 4], t[(f + 3) % 4]};
      for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
          const double plane = box[2 * axis + side];
          if (m.points[tri[0]][axis] == plane && m.points[tri[1]][axis] == plane &&
              m.points[tri[2]][axis] == plane) {
            m.triangles.push_back(tri);
            m.triangle_markers.push_back(1 + 2 * axis + side);
          }
        }
    }
  return m;
}

Surface icosphere(const Point3& c, double r, int level, int ref) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Point3> p = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                           {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                           {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> midpoint;
    auto m = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      p.push_back(mid(p[a], p[b]));
      return midpoint[key] = static_cast<int>(p.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    g.reserve(4 * f.size());
    for (const auto& T : f) {
      const int a = m(T[0], T[1]), b = m(T[1], T[2]), d = m(T[2], T[0]);
      g.push_back({T[0], a, d});
      g.push_back({T[1], b, a});
      g.push_back({T[2], d, b});
      g.push_back({a, b, d});
    }
    f = std::move(g);
  }
  Surface s;
  for (const auto& q : p) {
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    s.points.push_back({c[0] + r * q[0] / n, c[1] + r * q[1] / n, c[2] + r * q[2] / n});
  }
  s.triangles = f;
  s.refs.assign(f.size(), ref);
  return s;
}

VolumeMesh initial_volume_mesh(const std::string& spec_in, const std::string& base_dir,
                               double size) {
  const std::string spec = detail::trim(spec_in);
  COADAPT_CHECK(size > 0 && std::isfinite(size), "domain '", spec, "': the initial size ", size,
                " must be > 0");
  const Call c = parse_call(spec);
  auto with_name = [&](auto&& make) -> VolumeMesh {
    try {
      return make();
    } catch (const InputError& e) {
      throw InputError(detail::concat("domain '", spec, "': ", e.what()));
    }
  };
  TetMeshOptions options;
  options.size = [size](const Point3&) { return size; };
  if (c.name == "box") {
    const auto b = box_of(spec, c);
    int n[3];
    for (int i = 0; i < 3; ++i) {
      const double cells = std::ceil((b[2 * i + 1] - b[2 * i]) / size - 1e-9);
      COADAPT_CHECK(cells <= 2000, "domain '", spec, "': the initial size ", size, " gives ", cells,
                    " cubes along ", "xyz"[i], " (at most 2000)");
      n[i] = std::max(1, static_cast<int>(cells));
    }
    return structured_box(n[0], n[1], n[2], b);
  }
  if (c.name == "ball") {
    const BoundarySphere s = ball_of(spec, c);
    // The icosphere level whose edges (≈ 1.05 r / 2^level) are near the size.
    int level = 0;
    while (level < 9 && 1.05 * s.radius / std::pow(2.0, level) > 1.2 * size) ++level;
    VolumeMesh m = tetmesh(icosphere(s.centre, s.radius, level, s.marker), options);
    project_boundary(m, s);
    return m;
  }
  const std::string path = resolve(spec, base_dir);
  if (ends_with(spec, ".mesh") || ends_with(spec, ".msh")) {
    VolumeMesh m = read_volume_mesh(path);
    if (!m.tetrahedra.empty()) return m;
    COADAPT_CHECK(ends_with(spec, ".mesh"), path, ": a .msh domain must hold tetrahedra");
  }
  return with_name([&] { return tetmesh(read_surface(path), options); });
}

VolumeMesh refine_uniform(const VolumeMesh& in, const std::optional<BoundarySphere>& sphere) {
  VolumeMesh m;
  m.points = in.points;
  m.vertex_refs = in.vertex_refs;
  m.vertex_refs.resize(in.points.size(), 0);
  m.corners = in.corners;
  std::unordered_map<std::uint64_t, int> midpoint;
  midpoint.reserve(in.tetrahedra.size() * 2);
  auto edge = [&](int a, int b) {
    const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
                              static_cast<std::uint32_t>(std::max(a, b));
    const auto [it, fresh] = midpoint.emplace(key, m.n_vertices());
    if (fresh) {
      m.points.push_back(mid(in.points[a], in.points[b]));
      m.vertex_refs.push_back(0);
    }
    return it->second;
  };
  // Boundary triangles first: their midpoints are the ones projected.
  for (int f = 0; f < in.n_triangles(); ++f) {
    const auto& T = in.triangles[f];
    const int ab = edge(T[0], T[1]), bc = edge(T[1], T[2]), ca = edge(T[2], T[0]);
    const int marker = in.triangle_markers[f];
    if (sphere && marker == sphere->marker)
      for (const int v : {ab, bc, ca}) m.points[v] = onto(*sphere, m.points[v]);
    for (const auto& t : {std::array<int, 3>{T[0], ab, ca}, std::array<int, 3>{ab, T[1], bc},
                          std::array<int, 3>{ca, bc, T[2]}, std::array<int, 3>{ab, bc, ca}}) {
      m.triangles.push_back(t);
      m.triangle_markers.push_back(marker);
    }
  }
  m.edges.reserve(2 * in.edges.size());
  for (int e = 0; e < static_cast<int>(in.edges.size()); ++e) {
    const int c = edge(in.edges[e][0], in.edges[e][1]);
    m.edges.push_back({in.edges[e][0], c});
    m.edges.push_back({c, in.edges[e][1]});
    m.edge_markers.push_back(in.edge_markers[e]);
    m.edge_markers.push_back(in.edge_markers[e]);
  }
  m.tetrahedra.reserve(8 * in.tetrahedra.size());
  m.tetrahedron_regions.reserve(8 * in.tetrahedra.size());
  for (int t = 0; t < in.n_tetrahedra(); ++t) {
    const auto& T = in.tetrahedra[t];
    const int region = in.tetrahedron_regions.empty() ? 0 : in.tetrahedron_regions[t];
    const int a = T[0], b = T[1], c = T[2], d = T[3];
    const int ab = edge(a, b), ac = edge(a, c), ad = edge(a, d);
    const int bc = edge(b, c), bd = edge(b, d), cd = edge(c, d);
    // The corners: copies of the parent scaled by ½ about a vertex, so
    // positive like it.
    m.tetrahedra.push_back({a, ab, ac, ad});
    m.tetrahedra.push_back({ab, b, bc, bd});
    m.tetrahedra.push_back({ac, bc, c, cd});
    m.tetrahedra.push_back({ad, bd, cd, d});
    for (int i = 0; i < 4; ++i) m.tetrahedron_regions.push_back(region);
    // The octahedron around the shortest of its three diagonals.
    const std::array<std::array<int, 2>, 3> diagonal{{{ab, cd}, {ac, bd}, {ad, bc}}};
    int best = 0;
    for (int i = 1; i < 3; ++i)
      if (dist2(m.points[diagonal[i][0]], m.points[diagonal[i][1]]) <
          dist2(m.points[diagonal[best][0]], m.points[diagonal[best][1]]))
        best = i;
    const auto& e0 = diagonal[(best + 1) % 3];
    const auto& e1 = diagonal[(best + 2) % 3];
    // Around the diagonal: e0[0], e1[0], e0[1], e1[1] (opposite vertices of
    // the octahedron two apart).
    const int ring[4] = {e0[0], e1[0], e0[1], e1[1]};
    for (int i = 0; i < 4; ++i)
      push_positive(m, {diagonal[best][0], diagonal[best][1], ring[i], ring[(i + 1) % 4]}, region);
  }
  // Rounded midpoints (and the projection onto a sphere) could flatten a
  // child of a nearly flat parent: every child is checked exactly.
  const auto check = m.check();
  COADAPT_CHECK(check.ok, "uniform refinement of a ", in.n_tetrahedra(),
                "-tetrahedron mesh left an invalid mesh: ", check.message);
  return m;
}

}  // namespace coadapt
