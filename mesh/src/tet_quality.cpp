// Quality figures of tetrahedra and the independent validity check of a
// tetrahedral mesh against the surface it meshes: computed from the mesh as
// written, never from the mesher's own data structures.
#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/tetmesh.hpp"

namespace coadapt {

namespace {

using V3 = Point3;
inline V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const V3& a) { return std::sqrt(dot(a, a)); }

constexpr double kPi = 3.14159265358979323846;

struct TetFigures {
  double dmin, dmax, radius_ratio, mean_ratio;
};

TetFigures figures(const V3& p0, const V3& p1, const V3& p2, const V3& p3) {
  const V3 p[4] = {p0, p1, p2, p3};
  // Outward area vectors of the faces opposite each vertex.
  V3 n[4];
  const int f[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};
  double area = 0;
  for (int k = 0; k < 4; ++k) {
    const V3 c = cross(sub(p[f[k][1]], p[f[k][0]]), sub(p[f[k][2]], p[f[k][0]]));
    // Face k ordered with vertex k on its positive side: the outward normal is −c.
    n[k] = {-0.5 * c[0], -0.5 * c[1], -0.5 * c[2]};
    area += norm(n[k]);
  }
  double dmin = 180, dmax = 0, l2 = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      int k = -1, l = -1;
      for (int m = 0; m < 4; ++m)
        if (m != i && m != j) (k < 0 ? k : l) = m;
      // The edge (i, j) lies on faces k and l.
      const double c = -dot(n[k], n[l]) / (norm(n[k]) * norm(n[l]));
      const double angle = std::acos(std::clamp(c, -1.0, 1.0)) * 180 / kPi;
      dmin = std::min(dmin, angle);
      dmax = std::max(dmax, angle);
      const V3 e = sub(p[i], p[j]);
      l2 += dot(e, e);
    }
  const V3 a = sub(p1, p0), b = sub(p2, p0), c = sub(p3, p0);
  const double vol6 = dot(a, cross(b, c));
  const double V = vol6 / 6;
  const double r = 3 * V / area;
  // Circumcentre relative to p0: (|a|²(b×c) + |b|²(c×a) + |c|²(a×b)) / (2 a·(b×c)).
  const V3 bc = cross(b, c), ca = cross(c, a), ab = cross(a, b);
  const double aa = dot(a, a), bb = dot(b, b), cc = dot(c, c);
  const V3 o = {(aa * bc[0] + bb * ca[0] + cc * ab[0]) / (2 * vol6),
                (aa * bc[1] + bb * ca[1] + cc * ab[1]) / (2 * vol6),
                (aa * bc[2] + bb * ca[2] + cc * ab[2]) / (2 * vol6)};
  const double R = norm(o);
  const double mean_ratio = V > 0 ? 12 * std::cbrt(9 * V * V) / l2 : 0;
  return {dmin, dmax, V > 0 ? 3 * r / R : 0, mean_ratio};
}

}  // namespace

TetQuality tet_quality(const VolumeMesh& m) {
  TetQuality q;
  q.n_tetrahedra = m.n_tetrahedra();
  if (m.tetrahedra.empty()) return q;
  q.dihedral_min = 180;
  q.radius_ratio_min = q.mean_ratio_min = 1;
  double rr = 0, mr = 0;
  for (const auto& t : m.tetrahedra) {
    const auto f = figures(m.points[t[0]], m.points[t[1]], m.points[t[2]], m.points[t[3]]);
    q.dihedral_min = std::min(q.dihedral_min, f.dmin);
    q.dihedral_max = std::max(q.dihedral_max, f.dmax);
    q.radius_ratio_min = std::min(q.radius_ratio_min, f.radius_ratio);
    q.mean_ratio_min = std::min(q.mean_ratio_min, f.mean_ratio);
    rr += f.radius_ratio;
    mr += f.mean_ratio;
    q.below_10_degrees += f.dmin < 10;
  }
  q.radius_ratio_mean = rr / m.n_tetrahedra();
  q.mean_ratio_mean = mr / m.n_tetrahedra();
  return q;
}

std::vector<double> tet_mean_ratios(const VolumeMesh& m) {
  std::vector<double> out;
  out.reserve(m.tetrahedra.size());
  for (const auto& t : m.tetrahedra)
    out.push_back(
        figures(m.points[t[0]], m.points[t[1]], m.points[t[2]], m.points[t[3]]).mean_ratio);
  return out;
}

double edges_in_size_share(const VolumeMesh& m, const std::function<double(const Point3&)>& size) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(7 * m.tetrahedra.size());
  for (const auto& t : m.tetrahedra)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        edges.emplace_back(std::min(t[i], t[j]), std::max(t[i], t[j]));
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  if (edges.empty()) return 0;
  long long in = 0;
  for (const auto& [a, b] : edges) {
    const Point3& p = m.points[a];
    const Point3& q = m.points[b];
    const Point3 mid{0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]), 0.5 * (p[2] + q[2])};
    const double l = norm(sub(p, q)) / size(mid);
    in += l >= std::sqrt(0.5) && l <= std::sqrt(2.0);
  }
  return static_cast<double>(in) / static_cast<double>(edges.size());
}

MeshCheck check_tetmesh(const VolumeMesh& mesh, const Surface& surface, Recovery recovery,
                        double tolerance) {
  auto fail = [](std::string m) { return MeshCheck{false, std::move(m)}; };
  if (mesh.tetrahedra.empty()) return fail("the mesh has no tetrahedra");
  const MeshCheck basic = mesh.check();
  if (!basic.ok) return basic;

  // Faces of the meshed region's boundary: those with one tetrahedron, or
  // with two of different regions (interfaces, counted once).
  std::map<std::array<int, 3>, std::pair<int, int>> faces;  // sorted → (tet, other tet)
  const int f[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};
  for (int t = 0; t < mesh.n_tetrahedra(); ++t)
    for (const auto& fi : f) {
      std::array<int, 3> k{mesh.tetrahedra[t][fi[0]], mesh.tetrahedra[t][fi[1]],
                           mesh.tetrahedra[t][fi[2]]};
      std::sort(k.begin(), k.end());
      auto [it, fresh] = faces.emplace(k, std::make_pair(t, -1));
      if (!fresh) it->second.second = t;
    }
  std::vector<std::array<int, 3>> boundary;
  for (const auto& [k, ts] : faces)
    if (ts.second < 0 || mesh.tetrahedron_regions[ts.first] != mesh.tetrahedron_regions[ts.second])
      boundary.push_back(k);

  // Input triangles in a uniform grid of their bounding boxes.
  Point3 lo = surface.points[0], hi = lo;
  for (const auto& p : surface.points)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  const double diag = norm(sub(hi, lo));
  const double tol = tolerance * diag;
  const int nt = static_cast<int>(surface.triangles.size());
  const int cells = std::max(1, static_cast<int>(std::cbrt(nt / 2.0)));
  auto cell_of = [&](double x, int k) {
    const double w = hi[k] - lo[k];
    if (!(w > 0)) return 0;
    return std::clamp(static_cast<int>((x - lo[k]) / w * cells), 0, cells - 1);
  };
  std::vector<std::vector<int>> grid(static_cast<std::size_t>(cells) * cells * cells);
  for (int t = 0; t < nt; ++t) {
    int c0[3], c1[3];
    for (int k = 0; k < 3; ++k) {
      double a = surface.points[surface.triangles[t][0]][k], b = a;
      for (const int v : surface.triangles[t])
        a = std::min(a, surface.points[v][k]), b = std::max(b, surface.points[v][k]);
      c0[k] = cell_of(a - tol, k), c1[k] = cell_of(b + tol, k);
    }
    for (int i = c0[0]; i <= c1[0]; ++i)
      for (int j = c0[1]; j <= c1[1]; ++j)
        for (int l = c0[2]; l <= c1[2]; ++l) grid[(i * cells + j) * cells + l].push_back(t);
  }
  // Is point p on input triangle t (within tol of its plane and inside it)?
  auto on_triangle = [&](const Point3& p, int t) {
    const auto& T = surface.triangles[t];
    const Point3 &a = surface.points[T[0]], &b = surface.points[T[1]], &c = surface.points[T[2]];
    const V3 n = cross(sub(b, a), sub(c, a));
    const double nn = norm(n);
    if (std::abs(dot(sub(p, a), n)) > tol * nn) return false;
    // Barycentric signs in the plane, with the tolerance on the edges.
    const V3 e[3] = {sub(b, a), sub(c, b), sub(a, c)};
    const Point3* o[3] = {&a, &b, &c};
    for (int k = 0; k < 3; ++k) {
      const double s = dot(cross(e[k], sub(p, *o[k])), n) / nn;
      if (s < -tol * norm(e[k])) return false;
    }
    return true;
  };
  std::map<int, double> area_mesh, area_input;
  std::map<std::array<Point3, 3>, int> input_faces;  // constrained: faces by corners
  for (int t = 0; t < nt; ++t) {
    const auto& T = surface.triangles[t];
    area_input[surface.refs[t]] +=
        0.5 * norm(cross(sub(surface.points[T[1]], surface.points[T[0]]),
                         sub(surface.points[T[2]], surface.points[T[0]])));
    std::array<Point3, 3> key{surface.points[T[0]], surface.points[T[1]], surface.points[T[2]]};
    std::sort(key.begin(), key.end());
    input_faces[key] = t;
  }
  int matched_faces = 0;
  for (const auto& k : boundary) {
    const Point3 &a = mesh.points[k[0]], &b = mesh.points[k[1]], &c = mesh.points[k[2]];
    const Point3 g{(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
    const auto& cand =
        grid[(cell_of(g[0], 0) * cells + cell_of(g[1], 1)) * cells + cell_of(g[2], 2)];
    int host = -1;
    for (const int t : cand)
      if (on_triangle(g, t)) {
        // All three corners on the host's plane (they may lie in a coplanar neighbour).
        const auto& T = surface.triangles[t];
        const Point3 &p = surface.points[T[0]], &q = surface.points[T[1]],
                     &r = surface.points[T[2]];
        const V3 n = cross(sub(q, p), sub(r, p));
        const double nn = norm(n);
        if (std::abs(dot(sub(a, p), n)) <= tol * nn && std::abs(dot(sub(b, p), n)) <= tol * nn &&
            std::abs(dot(sub(c, p), n)) <= tol * nn) {
          host = t;
          break;
        }
      }
    if (host < 0)
      return fail(detail::concat("boundary face (", k[0], ", ", k[1], ", ", k[2], ") at (", g[0],
                                 ", ", g[1], ", ", g[2], ") lies on no input triangle"));
    area_mesh[surface.refs[host]] += 0.5 * norm(cross(sub(b, a), sub(c, a)));
    std::array<Point3, 3> key{a, b, c};
    std::sort(key.begin(), key.end());
    matched_faces += input_faces.count(key) > 0;
  }
  for (const auto& [ref, A] : area_input) {
    const double got = area_mesh.count(ref) ? area_mesh[ref] : 0;
    if (std::abs(got - A) > 1e-8 * A + tol * tol)
      return fail(detail::concat("the boundary faces of reference ", ref, " cover area ", got,
                                 " of the input's ", A, ": an input face is not recovered"));
  }
  if (recovery == Recovery::Constrained && matched_faces != nt)
    return fail(detail::concat(nt - matched_faces,
                               " input triangles are not faces of the mesh (constrained mode)"));
  return {true, {}};
}

}  // namespace coadapt
