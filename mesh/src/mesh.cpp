#include "coadapt/mesh/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>

#include "coadapt/common/error.hpp"

namespace coadapt {

namespace {

inline std::uint64_t edge_key(int a, int b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b));
  const auto hi = static_cast<std::uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

/// One half-edge: the directed edge (from, to) of triangle `tri`.
struct HalfEdge {
  std::uint64_t key;
  int from, to, tri;
};

/// All half-edges sorted by undirected key (then by triangle: deterministic).
/// Linear time: a counting sort by the key's lower vertex (stable, so the
/// triangles stay in order), then the few half-edges of each vertex by key.
/// (A comparison sort of 4.6M half-edges was most of the final check of a
/// 1.5M-triangle remesh.) The vertices must be in range (checked first).
std::vector<HalfEdge> sorted_half_edges(const Mesh& mesh) {
  const int nv = mesh.n_vertices();
  std::vector<int> start(nv + 1, 0);
  for (const auto& tri : mesh.triangles)
    for (int i = 0; i < 3; ++i) ++start[std::min(tri[i], tri[(i + 1) % 3]) + 1];
  for (int v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<HalfEdge> half(3 * mesh.triangles.size());
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (int t = 0; t < mesh.n_triangles(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (int i = 0; i < 3; ++i) {
      const int a = tri[i], b = tri[(i + 1) % 3];
      half[fill[std::min(a, b)]++] = {edge_key(a, b), a, b, t};
    }
  }
  for (int v = 0; v < nv; ++v)
    std::stable_sort(half.begin() + start[v], half.begin() + start[v + 1],
                     [](const HalfEdge& x, const HalfEdge& y) { return x.key < y.key; });
  return half;
}

std::string point_str(const Point2& p) { return detail::concat("(", p[0], ", ", p[1], ")"); }

}  // namespace

MeshCheck Mesh::check() const {
  auto fail = [](std::string m) { return MeshCheck{false, std::move(m)}; };
  const int nv = n_vertices();
  if (!triangle_regions.empty() && triangle_regions.size() != triangles.size())
    return fail(detail::concat("triangle_regions has ", triangle_regions.size(), " entries for ",
                               triangles.size(), " triangles"));
  if (edge_markers.size() != edges.size())
    return fail(detail::concat("edge_markers has ", edge_markers.size(), " entries for ",
                               edges.size(), " edges"));
  if (vertex_kinds.size() != points.size() || vertex_markers.size() != points.size())
    return fail(detail::concat("vertex classification has ", vertex_kinds.size(), "/",
                               vertex_markers.size(), " entries for ", nv, " vertices"));
  if (triangles.empty()) return fail("the mesh has no triangles");
  for (int v = 0; v < nv; ++v)
    if (!std::isfinite(points[v][0]) || !std::isfinite(points[v][1]))
      return fail(
          detail::concat("vertex ", v, " has a non-finite coordinate ", point_str(points[v])));

  std::vector<char> used(nv, 0);
  for (int t = 0; t < n_triangles(); ++t) {
    const auto& tri = triangles[t];
    for (int i = 0; i < 3; ++i) {
      if (tri[i] < 0 || tri[i] >= nv)
        return fail(detail::concat("triangle ", t, " references vertex ", tri[i], " outside [0, ",
                                   nv, ")"));
      used[tri[i]] = 1;
    }
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2])
      return fail(detail::concat("triangle ", t, " repeats a vertex (", tri[0], ", ", tri[1], ", ",
                                 tri[2], ")"));
    const int o = orient2d(points[tri[0]], points[tri[1]], points[tri[2]]);
    if (o == 0)
      return fail(detail::concat("triangle ", t, " is degenerate (collinear vertices ", tri[0],
                                 ", ", tri[1], ", ", tri[2], " at ", point_str(points[tri[0]]),
                                 ")"));
    if (o < 0)
      return fail(detail::concat("triangle ", t, " is inverted (clockwise vertices ", tri[0], ", ",
                                 tri[1], ", ", tri[2], " at ", point_str(points[tri[0]]), ")"));
  }
  for (int v = 0; v < nv; ++v)
    if (!used[v]) return fail(detail::concat("vertex ", v, " is not used by any triangle"));

  // Duplicated triangles (same vertex set) are caught below: positively
  // oriented both, they traverse their edges in the same direction.
  // Conformity and boundary edges.
  const auto half = sorted_half_edges(*this);
  std::vector<std::uint64_t> boundary_keys;
  for (std::size_t i = 0; i < half.size();) {
    std::size_t j = i;
    while (j < half.size() && half[j].key == half[i].key) ++j;
    const std::size_t count = j - i;
    if (count > 2)
      return fail(detail::concat("edge (", half[i].from, ", ", half[i].to, ") is shared by ", count,
                                 " triangles (non-manifold)"));
    if (count == 2 && half[i].from == half[i + 1].from) {
      auto a = triangles[half[i].tri], b = triangles[half[i + 1].tri];
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      if (a == b)
        return fail(
            detail::concat("triangles ", half[i].tri, " and ", half[i + 1].tri, " are duplicates"));
    }
    if (count == 2 && half[i].from == half[i + 1].from)
      return fail(detail::concat("triangles ", half[i].tri, " and ", half[i + 1].tri,
                                 " traverse edge (", half[i].from, ", ", half[i].to,
                                 ") in the same direction (inconsistent orientation)"));
    if (count == 1) boundary_keys.push_back(half[i].key);
    i = j;
  }

  std::vector<std::uint64_t> marked(edges.size());
  for (int e = 0; e < n_edges(); ++e) {
    const auto& ed = edges[e];
    if (ed[0] < 0 || ed[0] >= nv || ed[1] < 0 || ed[1] >= nv || ed[0] == ed[1])
      return fail(
          detail::concat("marked edge ", e, " (", ed[0], ", ", ed[1], ") has an invalid vertex"));
    marked[e] = edge_key(ed[0], ed[1]);
    const auto it = std::lower_bound(half.begin(), half.end(), marked[e],
                                     [](const HalfEdge& h, std::uint64_t k) { return h.key < k; });
    if (it == half.end() || it->key != marked[e])
      return fail(detail::concat("marked edge ", e, " (", ed[0], ", ", ed[1],
                                 ") is not an edge of any triangle"));
  }
  std::vector<std::uint64_t> marked_sorted = marked;
  std::sort(marked_sorted.begin(), marked_sorted.end());
  for (std::size_t i = 1; i < marked_sorted.size(); ++i)
    if (marked_sorted[i] == marked_sorted[i - 1])
      return fail(detail::concat("marked edge (", marked_sorted[i] >> 32, ", ",
                                 marked_sorted[i] & 0xffffffffu, ") is listed twice"));
  std::vector<int> boundary_degree(nv, 0);
  for (const auto k : boundary_keys) {
    const int a = static_cast<int>(k >> 32), b = static_cast<int>(k & 0xffffffffu);
    if (!std::binary_search(marked_sorted.begin(), marked_sorted.end(), k))
      return fail(detail::concat("boundary edge (", a, ", ", b, ") at ", point_str(points[a]),
                                 " has no marker (not listed in edges)"));
    ++boundary_degree[a];
    ++boundary_degree[b];
  }
  for (int v = 0; v < nv; ++v) {
    if (boundary_degree[v] % 2 != 0)
      return fail(
          detail::concat("the boundary is not closed at vertex ", v, " ", point_str(points[v])));
    if (boundary_degree[v] > 0 && vertex_kinds[v] == VertexKind::Interior)
      return fail(detail::concat("vertex ", v, " ", point_str(points[v]),
                                 " lies on the boundary but is classified interior"));
  }
  return {};
}

void Mesh::validate(const std::string& what) const {
  const auto c = check();
  COADAPT_CHECK(c.ok, what, ": invalid mesh: ", c.message);
}

void Mesh::classify_vertices(const std::vector<int>& required, double ridge_angle) {
  const int nv = n_vertices();
  vertex_kinds.assign(nv, VertexKind::Interior);
  vertex_markers.assign(nv, 0);
  // For each vertex: the marked edges at it.
  std::vector<std::vector<int>> at(nv);
  for (int e = 0; e < n_edges(); ++e) {
    at[edges[e][0]].push_back(e);
    at[edges[e][1]].push_back(e);
  }
  for (int v = 0; v < nv; ++v) {
    const auto& es = at[v];
    if (es.empty()) continue;
    vertex_markers[v] = edge_markers[es[0]];
    bool corner = es.size() != 2 || edge_markers[es[0]] != edge_markers[es[1]];
    if (!corner) {
      const int a = edges[es[0]][0] == v ? edges[es[0]][1] : edges[es[0]][0];
      const int b = edges[es[1]][0] == v ? edges[es[1]][1] : edges[es[1]][0];
      corner = turning_angle(points[a], points[v], points[b]) > ridge_angle;
    }
    vertex_kinds[v] = corner ? VertexKind::Corner : VertexKind::Boundary;
  }
  for (const int v : required) {
    COADAPT_CHECK(v >= 0 && v < nv, "required vertex ", v, " outside [0, ", nv, ")");
    vertex_kinds[v] = VertexKind::Corner;
  }
}

double turning_angle(const Point2& a, const Point2& v, const Point2& b) {
  const double ux = v[0] - a[0], uy = v[1] - a[1], wx = b[0] - v[0], wy = b[1] - v[1];
  const double cross = ux * wy - uy * wx, dot = ux * wx + uy * wy;
  return std::abs(std::atan2(cross, dot)) * 180 / M_PI;
}

double circle_curvature(const Point2& p0, const Point2& p1, const Point2& p2) {
  const double ux = p1[0] - p0[0], uy = p1[1] - p0[1], wx = p2[0] - p1[0], wy = p2[1] - p1[1];
  const double cross = ux * wy - uy * wx;
  if (cross == 0) return 0;
  return 2 * cross /
         (std::hypot(ux, uy) * std::hypot(wx, wy) * std::hypot(p2[0] - p0[0], p2[1] - p0[1]));
}

Point2 arc_point(const Point2& a, const Point2& b, double kappa, double s) {
  const double ex = b[0] - a[0], ey = b[1] - a[1];
  const Point2 chord{a[0] + s * ex, a[1] + s * ey};
  if (kappa == 0) return chord;
  const double L = std::hypot(ex, ey);
  // The arc's offset from the chord at s, as the difference of two square
  // roots rewritten as a quotient (no cancellation for small kappa):
  // d = κL²s(1 − s) / (√(1 − κ²(s − ½)²L²) + √(1 − κ²L²/4)).
  const double u = s - 0.5, k2 = kappa * kappa * L * L;
  const double d =
      kappa * L * L * s * (1 - s) /
      (std::sqrt(std::max(0.0, 1 - k2 * u * u)) + std::sqrt(std::max(0.0, 1 - k2 / 4)));
  // A path turning left (κ > 0) has its centre on the left: the arc bulges
  // to the right of a → b.
  return {chord[0] + d * ey / L, chord[1] - d * ex / L};
}

std::array<double, 2> boundary_arc_curvatures(const Point2* prev, const Point2& a, const Point2& b,
                                              const Point2* next) {
  if (!prev && !next) return {0, 0};
  const double ka = prev ? circle_curvature(*prev, a, b) : circle_curvature(a, b, *next);
  return {ka, next ? circle_curvature(a, b, *next) : ka};
}

Point2 boundary_arc_point(const Point2* prev, const Point2& a, const Point2& b, const Point2* next,
                          double s) {
  const auto [ka, kb] = boundary_arc_curvatures(prev, a, b, next);
  return arc_point(a, b, (1 - s) * ka + s * kb, s);
}

std::vector<std::array<int, 2>> boundary_neighbours(const Mesh& mesh) {
  std::vector<std::array<int, 2>> along(mesh.n_vertices(), {-1, -1});
  const auto add = [&](int v, int other, int marker) {
    if (mesh.vertex_kinds[v] != VertexKind::Boundary || mesh.vertex_markers[v] != marker) return;
    (along[v][0] < 0 ? along[v][0] : along[v][1]) = other;
  };
  for (int e = 0; e < mesh.n_edges(); ++e) {
    add(mesh.edges[e][0], mesh.edges[e][1], mesh.edge_markers[e]);
    add(mesh.edges[e][1], mesh.edges[e][0], mesh.edge_markers[e]);
  }
  return along;
}

std::array<const Point2*, 2> boundary_edge_beyond(const Mesh& mesh,
                                                  const std::vector<std::array<int, 2>>& along,
                                                  int a, int b) {
  const auto beyond = [&](int v, int from) -> const Point2* {
    if (mesh.vertex_kinds[v] != VertexKind::Boundary) return nullptr;
    const int x = along[v][0] == from ? along[v][1] : along[v][0];
    return x >= 0 && x != from ? &mesh.points[x] : nullptr;
  };
  return {beyond(a, b), beyond(b, a)};
}

Point2 boundary_edge_point(const Mesh& mesh, const std::vector<std::array<int, 2>>& along, int a,
                           int b, double s) {
  const auto [prev, next] = boundary_edge_beyond(mesh, along, a, b);
  return boundary_arc_point(prev, mesh.points[a], mesh.points[b], next, s);
}

double Mesh::area() const {
  double a = 0;
  for (const auto& t : triangles) a += signed_area(points[t[0]], points[t[1]], points[t[2]]);
  return a;
}

void Mesh::ensure_regions() {
  if (triangle_regions.size() != triangles.size()) triangle_regions.assign(triangles.size(), 0);
}

std::vector<std::array<int, 2>> unique_edges(const Mesh& mesh) {
  std::vector<std::uint64_t> keys;
  keys.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    for (int i = 0; i < 3; ++i) keys.push_back(edge_key(t[i], t[(i + 1) % 3]));
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<std::array<int, 2>> out(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i)
    out[i] = {static_cast<int>(keys[i] >> 32), static_cast<int>(keys[i] & 0xffffffffu)};
  return out;
}

Mesh refine_uniform(const Mesh& mesh) {
  const auto uedges = unique_edges(mesh);
  std::vector<std::uint64_t> keys(uedges.size());
  for (std::size_t i = 0; i < uedges.size(); ++i) keys[i] = edge_key(uedges[i][0], uedges[i][1]);
  const int nv = mesh.n_vertices();
  auto midpoint_index = [&](int a, int b) {
    const auto k = edge_key(a, b);
    const auto it = std::lower_bound(keys.begin(), keys.end(), k);
    return nv + static_cast<int>(it - keys.begin());
  };

  Mesh out;
  out.points = mesh.points;
  out.points.reserve(nv + uedges.size());
  for (const auto& e : uedges) {
    const auto& p = mesh.points[e[0]];
    const auto& q = mesh.points[e[1]];
    out.points.push_back({0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])});
  }
  // Midpoints of marked edges on their boundary curve (the chord's on a
  // straight one).
  std::vector<Point2> chord_midpoints;
  {
    const auto along = boundary_neighbours(mesh);
    for (const auto& [a, b] : mesh.edges) {
      Point2& x = out.points[midpoint_index(a, b)];
      const Point2 y = boundary_edge_point(mesh, along, a, b, 0.5);
      if (y == x) continue;
      if (chord_midpoints.empty()) chord_midpoints = out.points;
      x = y;
    }
  }
  out.vertex_kinds = mesh.vertex_kinds;
  out.vertex_markers = mesh.vertex_markers;
  out.vertex_kinds.resize(out.points.size(), VertexKind::Interior);
  out.vertex_markers.resize(out.points.size(), 0);

  out.triangles.reserve(4 * mesh.triangles.size());
  const bool has_regions = mesh.triangle_regions.size() == mesh.triangles.size();
  for (int t = 0; t < mesh.n_triangles(); ++t) {
    const auto [a, b, c] = mesh.triangles[t];
    const int ab = midpoint_index(a, b), bc = midpoint_index(b, c), ca = midpoint_index(c, a);
    out.triangles.push_back({a, ab, ca});
    out.triangles.push_back({ab, b, bc});
    out.triangles.push_back({ca, bc, c});
    out.triangles.push_back({ab, bc, ca});
    const int r = has_regions ? mesh.triangle_regions[t] : 0;
    for (int i = 0; i < 4; ++i) out.triangle_regions.push_back(r);
  }
  out.edges.reserve(2 * mesh.edges.size());
  for (int e = 0; e < mesh.n_edges(); ++e) {
    const auto [a, b] = mesh.edges[e];
    const int m = midpoint_index(a, b);
    out.edges.push_back({a, m});
    out.edges.push_back({m, b});
    out.edge_markers.push_back(mesh.edge_markers[e]);
    out.edge_markers.push_back(mesh.edge_markers[e]);
    out.vertex_kinds[m] = VertexKind::Boundary;
    out.vertex_markers[m] = mesh.edge_markers[e];
  }
  // A thin element at a concave boundary can be inverted by the curved
  // midpoint: then the chords' midpoints (the input's geometry, refined).
  if (!chord_midpoints.empty() && !out.check().ok) out.points = std::move(chord_midpoints);
  return out;
}

PointLocator::PointLocator(const Mesh& mesh) : mesh_(mesh) {
  // Adjacency from the vertex–triangle incidence (counting sort, linear):
  // the neighbour across edge i of t is the other triangle at vertex
  // v[i+1] that also has v[i+2].
  const int nt = mesh_.n_triangles(), nv = mesh_.n_vertices();
  std::vector<int> start(static_cast<std::size_t>(nv) + 1, 0),
      incident(3 * static_cast<std::size_t>(nt));
  for (const auto& tri : mesh_.triangles)
    for (const int v : tri) ++start[v + 1];
  for (int v = 0; v < nv; ++v) start[v + 1] += start[v];
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int t = 0; t < nt; ++t)
      for (const int v : mesh_.triangles[t]) incident[fill[v]++] = t;
  }
  neighbor_.assign(mesh_.triangles.size(), {-1, -1, -1});
  for (int t = 0; t < nt; ++t) {
    const auto& tri = mesh_.triangles[t];
    for (int i = 0; i < 3; ++i) {
      if (neighbor_[t][i] != -1) continue;
      const int a = tri[(i + 1) % 3], b = tri[(i + 2) % 3];
      for (int k = start[a]; k < start[a + 1]; ++k) {
        const int s = incident[k];
        const auto& o = mesh_.triangles[s];
        if (s == t || (o[0] != b && o[1] != b && o[2] != b)) continue;
        const int j = o[0] != a && o[0] != b   ? 0
                      : o[1] != a && o[1] != b ? 1
                                               : 2;  // opposite (a, b)
        neighbor_[t][i] = s;
        neighbor_[s][j] = t;
        break;
      }
    }
  }
  // Bucket grid of the triangle centroids, about two triangles per cell
  // (counting sort: every triangle of a cell).
  if (nt == 0) return;
  double x1 = -INFINITY, y1 = -INFINITY;
  x0_ = y0_ = INFINITY;
  for (const auto& p : mesh_.points) {
    x0_ = std::min(x0_, p[0]), y0_ = std::min(y0_, p[1]);
    x1 = std::max(x1, p[0]), y1 = std::max(y1, p[1]);
  }
  const int g = std::max(1, static_cast<int>(std::sqrt(0.5 * nt)));
  gx_ = gy_ = g;
  cell_x_ = std::max(1e-300, (x1 - x0_) / g), cell_y_ = std::max(1e-300, (y1 - y0_) / g);
  std::vector<int> cell_of(nt);
  cell_start_.assign(static_cast<std::size_t>(g) * g + 1, 0);
  for (int t = 0; t < nt; ++t) {
    const auto& tri = mesh_.triangles[t];
    const double cx =
        (mesh_.points[tri[0]][0] + mesh_.points[tri[1]][0] + mesh_.points[tri[2]][0]) / 3;
    const double cy =
        (mesh_.points[tri[0]][1] + mesh_.points[tri[1]][1] + mesh_.points[tri[2]][1]) / 3;
    const int i = std::clamp(static_cast<int>((cx - x0_) / cell_x_), 0, gx_ - 1);
    const int j = std::clamp(static_cast<int>((cy - y0_) / cell_y_), 0, gy_ - 1);
    cell_of[t] = j * gx_ + i;
    ++cell_start_[cell_of[t] + 1];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_tris_.resize(nt);
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (int t = 0; t < nt; ++t) cell_tris_[fill[cell_of[t]]++] = t;
}

double PointLocator::violation(int t, const Point2& p) const {
  const auto& tri = mesh_.triangles[t];
  const double A = signed_area(mesh_.points[tri[0]], mesh_.points[tri[1]], mesh_.points[tri[2]]);
  double v = 0;
  for (int i = 0; i < 3; ++i)
    v += std::max(
        0.0, -signed_area(mesh_.points[tri[(i + 1) % 3]], mesh_.points[tri[(i + 2) % 3]], p) / A);
  return v;
}

int PointLocator::near(const Point2& p) const {
  if (cell_tris_.empty()) return 0;
  const double fx = (p[0] - x0_) / cell_x_, fy = (p[1] - y0_) / cell_y_;
  const int i = std::isfinite(fx) ? std::clamp(static_cast<int>(fx), 0, gx_ - 1) : 0;
  const int j = std::isfinite(fy) ? std::clamp(static_cast<int>(fy), 0, gy_ - 1) : 0;
  // The ring of cells at distance r around (i, j), from r = 0 until one
  // holds triangles, and one ring more (a triangle holding p may have its
  // centroid a cell further): the triangle of least violation among them.
  int best = -1, found_ring = -1;
  double best_v = INFINITY;
  for (int r = 0; r < std::max(gx_, gy_) && (found_ring < 0 || r <= found_ring + 1); ++r) {
    for (int b = std::max(0, j - r); b <= std::min(gy_ - 1, j + r); ++b)
      for (int a = std::max(0, i - r); a <= std::min(gx_ - 1, i + r); ++a) {
        if (std::max(std::abs(a - i), std::abs(b - j)) != r) continue;
        const std::size_t c = static_cast<std::size_t>(b) * gx_ + a;
        for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
          const int t = cell_tris_[k];
          const double v = violation(t, p);
          if (v < best_v) best_v = v, best = t;
          if (v == 0) return t;
        }
      }
    if (best >= 0 && found_ring < 0) found_ring = r;
  }
  return best >= 0 ? best : 0;
}

bool PointLocator::walk(const Point2& p, int& t) const {
  // Visibility walk with a rotating start edge (avoids cycles in non-Delaunay
  // meshes); bounded.
  const int nt = mesh_.n_triangles();
  const int max_steps = 64 + 4 * static_cast<int>(std::sqrt(static_cast<double>(nt)));
  int from = -1;  // the triangle the walk came from: p is on its side of their edge
  for (int step = 0; step < max_steps; ++step) {
    const auto& tri = mesh_.triangles[t];
    int next = -2;
    for (int k = 0; k < 3; ++k) {
      const int i = (k + step) % 3;
      if (neighbor_[t][i] == from && from >= 0) continue;  // (the same exact test, reversed)
      const auto& a = mesh_.points[tri[(i + 1) % 3]];
      const auto& b = mesh_.points[tri[(i + 2) % 3]];
      if (orient2d(a, b, p) < 0) {
        next = neighbor_[t][i];
        break;
      }
    }
    if (next == -2) return true;
    if (next == -1) return false;  // outside, across a boundary edge
    from = t;
    t = next;
  }
  return false;
}

PointLocation PointLocator::locate(const Point2& p, int hint) const {
  const int nt = mesh_.n_triangles();
  COADAPT_CHECK(nt > 0, "point location in an empty mesh");
  int t = (hint >= 0 && hint < nt) ? hint : 0;
  auto violation = [&](int s) { return this->violation(s, p); };
  bool found = walk(p, t);
  if (!found) {
    // The walk left the mesh: at a boundary point a rounding error outside
    // (the triangle it left is the one), or across a hole or a re-entrant
    // corner in between: the triangles with centroids near the point (the
    // one holding it, or the nearest to it), and a walk from there.
    int s = near(p);
    if (violation(s) > 0 && !walk(p, s) && violation(s) >= violation(t)) s = t;
    t = s;
    found = violation(t) <= 1e-9;
  }
  if (!found) {
    // Outside or lost: take the triangle whose barycentric violation is smallest.
    double best_v = violation(t);
    int best = t;
    for (int s = 0; s < nt; ++s) {
      const double v = violation(s);
      if (v < best_v) {
        best_v = v;
        best = s;
      }
    }
    t = best;
  }
  PointLocation loc;
  loc.triangle = t;
  const auto& tri = mesh_.triangles[t];
  const auto& a = mesh_.points[tri[0]];
  const auto& b = mesh_.points[tri[1]];
  const auto& c = mesh_.points[tri[2]];
  const double area = signed_area(a, b, c);
  double w[3] = {signed_area(p, b, c) / area, signed_area(a, p, c) / area,
                 signed_area(a, b, p) / area};
  double sum = 0;
  for (double& x : w) {
    x = std::max(0.0, x);
    sum += x;
  }
  for (int i = 0; i < 3; ++i) loc.weights[i] = sum > 0 ? w[i] / sum : 1.0 / 3.0;
  return loc;
}

double PointLocator::interpolate(const std::vector<double>& vertex_values, const Point2& p,
                                 int& hint) const {
  COADAPT_CHECK(vertex_values.size() == mesh_.points.size(),
                "interpolation: ", vertex_values.size(), " values for ", mesh_.points.size(),
                " vertices");
  const PointLocation loc = locate(p, hint);
  hint = loc.triangle;
  const auto& tri = mesh_.triangles[loc.triangle];
  return loc.weights[0] * vertex_values[tri[0]] + loc.weights[1] * vertex_values[tri[1]] +
         loc.weights[2] * vertex_values[tri[2]];
}

}  // namespace coadapt
