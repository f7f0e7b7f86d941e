// The surface mesher: a metric remesher on a surface (splits at the metric
// midpoint, collapses under the link condition, metric-Delaunay flips; new
// and moved vertices projected onto the geometry) and the ACVT optimisation
// of the vertices as generators of anisotropic Voronoi regions restricted to
// the surface, the regions computed on a fine reference triangulation.
#include "coadapt/mesh/surfmesh.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <initializer_list>
#include <numeric>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "bucket_sort.hpp"
#include "coadapt/common/error.hpp"
#include "surface_vector.hpp"

namespace coadapt {

using namespace surface_vector;

namespace {

constexpr double kSqrt2 = 1.4142135623730951;

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}
std::array<int, 2> key_edge(std::uint64_t k) {
  return {static_cast<int>(k >> 32), static_cast<int>(k & 0xffffffffu)};
}

double bilinear(const Tensor3& m, const Point3& u, const Point3& v) {
  return m.m11 * u[0] * v[0] + m.m22 * u[1] * v[1] + m.m33 * u[2] * v[2] +
         m.m12 * (u[0] * v[1] + u[1] * v[0]) + m.m13 * (u[0] * v[2] + u[2] * v[0]) +
         m.m23 * (u[1] * v[2] + u[2] * v[1]);
}
Point3 mul(const Tensor3& m, const Point3& v) {
  return {m.m11 * v[0] + m.m12 * v[1] + m.m13 * v[2], m.m12 * v[0] + m.m22 * v[1] + m.m23 * v[2],
          m.m13 * v[0] + m.m23 * v[1] + m.m33 * v[2]};
}

/// Area of a triangle in a constant metric, from the Gram matrix of two edges.
double metric_area(const Tensor3& m, const Point3& e1, const Point3& e2) {
  const double g11 = m.quad(e1), g22 = m.quad(e2), g12 = bilinear(m, e1, e2);
  return 0.5 * std::sqrt(std::max(0.0, g11 * g22 - g12 * g12));
}

/// 4√3 |T|_M / Σ ℓ²_M in the mean metric: 1 for the metric's equilateral triangle.
double triangle_quality(const Point3& a, const Point3& b, const Point3& c, const Tensor3& ma,
                        const Tensor3& mb, const Tensor3& mc) {
  const Tensor3 m = (1.0 / 3) * (ma + mb + mc);
  const Point3 e1 = sub(b, a), e2 = sub(c, a), e3 = sub(c, b);
  const double s = m.quad(e1) + m.quad(e2) + m.quad(e3);
  return s > 0 ? 4 * std::sqrt(3.0) * metric_area(m, e1, e2) / s : 0;
}

/// √det of the metric restricted to the tangent plane of normal n.
double tangent_density(const Tensor3& m, const Point3& n) {
  const Point3 u = unit(perpendicular(n)), w = cross(n, u);
  return 2 * metric_area(m, u, w);
}

Point3 solve3(const Tensor3& a, const Point3& b) {
  Eigen::Matrix3d m;
  m << a.m11, a.m12, a.m13, a.m12, a.m22, a.m23, a.m13, a.m23, a.m33;
  const Eigen::Vector3d x = m.ldlt().solve(Eigen::Vector3d(b[0], b[1], b[2]));
  return {x[0], x[1], x[2]};
}

enum Kind : char { Free = 0, Feature = 1, Corner = 2 };

/// The edges of the live triangles, sorted by key, each with its one or two
/// triangles (−1 for none, the smaller index first). Rebuilt once per pass
/// by a bucket sort on the edges' smaller vertex, linear in the edges, with
/// no allocation per edge as a hash map has.
class EdgeTable {
 public:
  using Entry = std::pair<std::uint64_t, std::array<int, 2>>;
  void build(std::size_t n, const std::vector<std::array<int, 3>>& t,
             const std::vector<char>& alive) {
    half_.clear();
    for (std::size_t i = 0; i < t.size(); ++i)
      if (alive[i])
        for (int k = 0; k < 3; ++k) {
          const int a = t[i][k], b = t[i][(k + 1) % 3];
          half_.push_back({std::min(a, b), std::max(a, b), static_cast<int>(i)});
        }
    // Stable: triangle indices stay ascending within an edge.
    const auto bucket = detail::bucket_sort(
        half_, n, [](const Half& h) { return static_cast<std::size_t>(h.a); },
        [](const Half& x, const Half& y) { return x.b < y.b; });
    e_.clear();
    start_.assign(n + 1, 0);
    for (std::size_t v = 0; v < n; ++v) {
      for (std::size_t i = bucket[v]; i < bucket[v + 1]; ++i) {
        const std::uint64_t k =
            (static_cast<std::uint64_t>(v) << 32) | static_cast<std::uint32_t>(half_[i].b);
        if (!e_.empty() && e_.back().first == k)
          e_.back().second[1] = half_[i].t;
        else
          e_.push_back({k, {half_[i].t, -1}});
      }
      start_[v + 1] = static_cast<int>(e_.size());
    }
  }
  /// The entry of an edge of the table.
  const std::array<int, 2>& at(std::uint64_t k) const { return find(k)->second; }
  bool contains(std::uint64_t k) const { return find(k) != e_.end(); }
  std::size_t size() const { return e_.size(); }
  std::vector<Entry>::const_iterator begin() const { return e_.begin(); }
  std::vector<Entry>::const_iterator end() const { return e_.end(); }

 private:
  std::vector<Entry>::const_iterator find(std::uint64_t k) const {
    const std::size_t a = k >> 32;
    if (a + 1 >= start_.size()) return e_.end();
    // Sorted within the vertex's bucket (a fan's apex can have thousands).
    const auto b = e_.begin() + start_[a], e = e_.begin() + start_[a + 1];
    const auto it =
        std::lower_bound(b, e, k, [](const Entry& x, std::uint64_t y) { return x.first < y; });
    return it != e && it->first == k ? it : e_.end();
  }
  struct Half {
    int a, b, t;  ///< a < b, and the triangle
  };
  std::vector<Entry> e_;
  std::vector<int> start_;
  std::vector<Half> half_;
};

/// The triangles of each vertex, compressed rows.
class VertexTriangles {
 public:
  struct Range {
    const int *b, *e;
    const int* begin() const { return b; }
    const int* end() const { return e; }
    bool empty() const { return b == e; }
  };
  void build(std::size_t n, const std::vector<std::array<int, 3>>& t,
             const std::vector<char>& alive) {
    start_.assign(n + 1, 0);
    for (std::size_t i = 0; i < t.size(); ++i)
      if (alive[i])
        for (int v : t[i]) ++start_[v + 1];
    for (std::size_t v = 0; v < n; ++v) start_[v + 1] += start_[v];
    items_.resize(start_[n]);
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < t.size(); ++i)
      if (alive[i])
        for (int v : t[i]) items_[fill[v]++] = static_cast<int>(i);
  }
  Range operator[](int v) const {
    return {items_.data() + start_[v], items_.data() + start_[v + 1]};
  }

 private:
  std::vector<int> start_, items_;
};

/// The mesh being adapted: dead vertices and triangles stay in place (with
/// a redirect for collapsed vertices) until the final compaction, so that
/// sample owners and indices survive the passes.
struct Work {
  const SurfaceGeometry& geo;
  MetricFunction3 metric;
  double metric_scale = 1;
  std::vector<Point3> x;
  std::vector<Tensor3> m;
  std::vector<Point3> nrm;  ///< the geometry's normal at each vertex
  std::vector<int> piece;   ///< the geometry's piece (input triangle) under each vertex
  std::vector<char> kind, alive;
  std::vector<int> redirect;
  std::vector<std::array<int, 3>> t;
  std::vector<char> t_alive;
  std::unordered_set<std::uint64_t> feature;
  /// (Most surfaces have no features, and a lookup in an empty set still
  /// hashes.)
  bool is_feature(std::uint64_t k) const { return !feature.empty() && feature.count(k) > 0; }
  EdgeTable edge_tris;
  VertexTriangles vtris;
  /// Smallest cosine between a triangle's normal and the geometry's.
  double min_cos = 0.4;
  SurfMeshReport* report = nullptr;

  Work(const SurfaceGeometry& g, MetricFunction3 mf) : geo(g), metric(std::move(mf)) {}

  Tensor3 metric_at(const Point3& p) const { return metric_scale * metric(p); }

  int add_vertex(const Point3& p, char k, const Point3& n) {
    x.push_back(p);
    m.push_back(metric_at(p));
    nrm.push_back(n);
    piece.push_back(-1);
    kind.push_back(k);
    alive.push_back(1);
    ++alive_count;
    redirect.push_back(-1);
    return static_cast<int>(x.size()) - 1;
  }
  void add_triangle(const std::array<int, 3>& tri) {
    t.push_back(tri);
    t_alive.push_back(1);
    stale = true;
  }
  int n_alive() const { return alive_count; }
  int alive_count = 0;

  void rescale(double s) {
    for (auto& q : m) q = (s / metric_scale) * q;
    metric_scale = s;
  }

  /// The edge table and the vertex → triangles lists, when the
  /// connectivity changed since they were built (moves do not change them:
  /// the ACVT's flip passes and the polish's rounds often find no flip).
  void build() {
    if (!stale) return;
    edge_tris.build(x.size(), t, t_alive);
    vtris.build(x.size(), t, t_alive);
    stale = false;
  }
  bool stale = true;  ///< t or t_alive changed since build()
  std::vector<int> neighbours(int v) const {
    std::vector<int> n;
    for (int tr : vtris[v])
      if (t_alive[tr])
        for (int w : t[tr])
          if (w != v) n.push_back(w);
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    return n;
  }
  double length(int a, int b) const { return edge_length(x[a], x[b], m[a], m[b]); }
  double quality(const std::array<int, 3>& tr) const {
    return triangle_quality(x[tr[0]], x[tr[1]], x[tr[2]], m[tr[0]], m[tr[1]], m[tr[2]]);
  }
  /// Positively oriented against the geometry's normal at the centroid
  /// (exact orientation of the triangle and a point off it along the
  /// normal), and not folded away from the surface beyond `min_cos`.
  bool valid(const Point3& a, const Point3& b, const Point3& c, const Point3& n) const {
    if (collinear3d(a, b, c)) return false;
    const double l = norm(sub(b, a)) + norm(sub(c, a));
    if (orient3d(a, b, c, add(a, scale(n, l))) <= 0) return false;
    return dot(unit(cross(sub(b, a), sub(c, a))), n) >= min_cos;
  }
  /// The normal of a triangle's place on the surface: the mean of its free
  /// vertices' (one geometry query per vertex placed, not per test). A
  /// vertex on a ridge has one normal per side and its stored one is
  /// either side's: a cone's base normal would make every triangle up the
  /// side look folded. A triangle with no free vertex asks the geometry at
  /// its centroid, from its first vertex's piece.
  Point3 normal_under(const std::array<const Point3*, 3>& p, const std::array<const Point3*, 3>& n,
                      const std::array<char, 3>& k, int hint) const {
    Point3 sum{0, 0, 0};
    bool free = false;
    for (int i = 0; i < 3; ++i)
      if (k[i] == Free) sum = add(sum, *n[i]), free = true;
    if (free) return unit(sum);
    Point3 c = scale(add(add(*p[0], *p[1]), *p[2]), 1.0 / 3), nc;
    geo.project(c, &nc, &hint);
    return nc;
  }
  bool valid(const std::array<int, 3>& tr) const {
    return valid(
        x[tr[0]], x[tr[1]], x[tr[2]],
        normal_under({&x[tr[0]], &x[tr[1]], &x[tr[2]]}, {&nrm[tr[0]], &nrm[tr[1]], &nrm[tr[2]]},
                     {kind[tr[0]], kind[tr[1]], kind[tr[2]]}, piece[tr[0]]));
  }
  /// p placed on the surface (or its feature curve), with the normal there.
  Point3 project(const Point3& p, char k, Point3* n, int* hint) const {
    const Point3 q = k == Feature ? geo.project_to_feature(p) : geo.project(p, n, hint);
    if (k == Feature) *n = geo.normal(q);
    return q;
  }
  void place(int v, const Point3& p) {
    x[v] = project(p, kind[v], &nrm[v], &piece[v]);
    m[v] = metric_at(x[v]);
  }
  /// Where on a→b the metric length from a equals that from b, for a
  /// length density varying geometrically between the ends.
  Point3 midpoint(int a, int b) const {
    const Point3 e = sub(x[b], x[a]);
    const double la = std::sqrt(m[a].quad(e)), lb = std::sqrt(m[b].quad(e));
    const double r = lb / la;
    const double s = std::abs(r - 1) < 1e-9 ? 0.5 : std::log((1 + r) / 2) / std::log(r);
    return add(x[a], scale(e, s));
  }

  // ---- passes ------------------------------------------------------------

  int split_pass(double above, int limit = 1 << 30) {
    build();
    std::vector<std::pair<double, std::uint64_t>> longs;
    for (const auto& [k, ts] : edge_tris) {
      const auto [a, b] = key_edge(k);
      const double l = length(a, b);
      if (l > above) longs.push_back({l, k});
    }
    std::sort(longs.begin(), longs.end(), std::greater<>());
    std::vector<char> locked(t.size(), 0);
    int splits = 0;
    for (const auto& [l, k] : longs) {
      if (splits >= limit) break;
      const auto ts = edge_tris.at(k);
      if (locked[ts[0]] || (ts[1] >= 0 && locked[ts[1]])) continue;
      const auto [a, b] = key_edge(k);
      const bool on_feature = is_feature(k);
      Point3 np;
      int hint = piece[a];
      const Point3 p = project(midpoint(a, b), on_feature ? Feature : Free, &np, &hint);
      // Where the edge is as long as the surface is thin, its midpoint can
      // project across a thin part: the halves must be shorter than the edge.
      const Tensor3 mp = metric_at(p);
      if (edge_length(x[a], p, m[a], mp) >= l || edge_length(p, x[b], mp, m[b]) >= l) continue;
      std::vector<std::array<int, 3>> made;
      std::vector<int> replaced;
      bool ok = true;
      for (int tr : ts) {
        if (tr < 0) continue;
        auto tri = t[tr];
        while (!((tri[0] == a && tri[1] == b) || (tri[0] == b && tri[1] == a)))
          tri = {tri[1], tri[2], tri[0]};
        // (u, v, w) → (u, p, w) and (p, v, w); p's index is filled in below.
        const Point3 &u = x[tri[0]], &v = x[tri[1]], &w = x[tri[2]];
        const Point3 &nu = nrm[tri[0]], &nv = nrm[tri[1]], &nw = nrm[tri[2]];
        const char ku = kind[tri[0]], kv = kind[tri[1]], kw = kind[tri[2]];
        const char kp = on_feature ? Feature : Free;
        if (!valid(u, p, w, normal_under({&u, &p, &w}, {&nu, &np, &nw}, {ku, kp, kw}, hint)) ||
            !valid(p, v, w, normal_under({&p, &v, &w}, {&np, &nv, &nw}, {kp, kv, kw}, hint)))
          ok = false;
        made.push_back({tri[0], -1, tri[2]});
        made.push_back({-1, tri[1], tri[2]});
        replaced.push_back(tr);
      }
      if (!ok) continue;
      const int nv = add_vertex(p, on_feature ? Feature : Free, np);
      piece[nv] = hint;
      for (auto& tri : made)
        for (int& q : tri)
          if (q < 0) q = nv;
      for (std::size_t i = 0; i < replaced.size(); ++i) {
        t[replaced[i]] = made[2 * i];
        add_triangle(made[2 * i + 1]);
        locked.push_back(1);
        locked[replaced[i]] = 1;
      }
      if (on_feature) {
        feature.erase(k);
        feature.insert(edge_key(a, nv));
        feature.insert(edge_key(nv, b));
      }
      ++splits;
    }
    if (report) report->splits += splits;
    return splits;
  }

  /// Whether a's kind lets it move onto b along the edge k.
  bool may_move(int a, int b, std::uint64_t k) const {
    if (kind[a] == Corner) return false;
    return kind[a] != Feature || (is_feature(k) && kind[b] != Free);
  }
  /// The link condition: a and b (their sorted rings na, nb) share exactly
  /// the edge's opposite vertices.
  bool link_condition(std::uint64_t k, const std::vector<int>& na,
                      const std::vector<int>& nb) const {
    const auto ts = edge_tris.at(k);
    const std::size_t n_edge_tris = ts[1] >= 0 ? 2 : 1;
    std::size_t common = 0;
    for (auto i = na.begin(), j = nb.begin(); i != na.end() && j != nb.end();)
      if (*i < *j) {
        ++i;
      } else if (*j < *i) {
        ++j;
      } else {
        if (++common > n_edge_tris) return false;
        ++i, ++j;
      }
    return common == n_edge_tris;
  }
  /// Whether a → b (a removed) keeps the mesh valid, given the link
  /// condition and a's kind (`may_move`); the smallest new quality. The
  /// metric lengths are tested before the exact predicates: coarsening
  /// refuses most candidates for an edge that would be too long.
  bool collapsible(int a, int b, double max_new, const std::vector<int>& na,
                   const std::vector<int>& nb, double* worst) const {
    for (int w : na)
      if (w != b && !std::binary_search(nb.begin(), nb.end(), w) && length(b, w) > max_new)
        return false;
    double q = 1, before = 1;
    for (int tr : vtris[a]) {
      if (!t_alive[tr]) continue;
      auto tri = t[tr];
      before = std::min(before, quality(tri));
      if (std::find(tri.begin(), tri.end(), b) != tri.end()) continue;
      for (int& v : tri)
        if (v == a) v = b;
      if (!valid(tri)) return false;
      q = std::min(q, quality(tri));
    }
    // No collapse leaves a triangle below 0.05, unless the ring already had
    // one as bad: a fine fan's needles (a CAD disc's rim, 5,000 around) are
    // far below it, and only collapses remove them.
    if (q < std::min(0.05, before)) return false;
    *worst = q;
    return true;
  }

  int collapse_pass(double below, int limit = 1 << 30, double max_new = kSqrt2) {
    build();
    std::vector<std::pair<double, std::uint64_t>> shorts;
    for (const auto& [k, ts] : edge_tris) {
      const auto [a, b] = key_edge(k);
      const double l = length(a, b);
      if (l < below) shorts.push_back({l, k});
    }
    std::sort(shorts.begin(), shorts.end());
    std::vector<char> locked(x.size(), 0);
    int collapses = 0;
    for (const auto& [l, k] : shorts) {
      if (collapses >= limit) break;
      const auto [a0, b0] = key_edge(k);
      if (locked[a0] || locked[b0] || n_alive() <= 4) continue;
      const bool move_a = may_move(a0, b0, k), move_b = may_move(b0, a0, k);
      if (!move_a && !move_b) continue;
      const auto n0 = neighbours(a0), n1 = neighbours(b0);
      if (!link_condition(k, n0, n1)) continue;
      double qa = -1, qb = -1;
      const bool ab = move_a && collapsible(a0, b0, max_new, n0, n1, &qa),
                 ba = move_b && collapsible(b0, a0, max_new, n1, n0, &qb);
      if (!ab && !ba) continue;
      const int a = (ab && (!ba || qa >= qb)) ? a0 : b0, b = a == a0 ? b0 : a0;
      // Only a and b: the other vertices' triangle lists stay right (a
      // triangle keeps its index when a becomes b, dead ones are skipped).
      locked[a] = locked[b] = 1;
      const auto& ring = a == a0 ? n0 : n1;
      for (int tr : vtris[a]) {
        if (!t_alive[tr]) continue;
        auto& tri = t[tr];
        if (std::find(tri.begin(), tri.end(), b) != tri.end()) {
          t_alive[tr] = 0;
          continue;
        }
        for (int& v : tri)
          if (v == a) v = b;
      }
      if (feature.erase(k))
        for (int w : ring)
          if (feature.erase(edge_key(a, w))) feature.insert(edge_key(b, w));
      alive[a] = 0;
      --alive_count;
      redirect[a] = b;
      ++collapses;
    }
    if (report) report->collapses += collapses;
    if (collapses > 0) stale = true;
    return collapses;
  }

  /// Metric-Delaunay flips: the edge a–b of triangles (a, b, c) and (b, a, d)
  /// becomes c–d when the angles at c and d, measured in the mean metric of
  /// the four vertices, sum to more than π.
  /// With `by_valence`, flips instead toward valence 6 at free vertices
  /// (Botsch & Kobbelt), when the pair's worst quality stays within 10 %:
  /// Delaunay flips cannot remove the valence defects the passes leave, and
  /// the ACVT cannot move them out.
  int flip_pass(bool by_valence = false) {
    build();
    std::vector<char> locked(t.size(), 0);
    // The edges now: the table's, less those flipped away, plus those made.
    std::unordered_set<std::uint64_t> removed, made;
    const auto exists = [&](std::uint64_t k) {
      return made.count(k) || (edge_tris.contains(k) && !removed.count(k));
    };
    std::vector<int> valence(x.size(), 0);
    for (const auto& [k, ts] : edge_tris) {
      const auto [u, v] = key_edge(k);
      ++valence[u], ++valence[v];
    }
    const auto deviation = [&](int v, int change) {
      const int d = valence[v] + change - 6;
      return kind[v] == Free ? d * d : 0;
    };
    int flips = 0;
    for (const auto& [k, ts] : edge_tris) {  // in key order: deterministic
      if (ts[1] < 0 || locked[ts[0]] || locked[ts[1]] || is_feature(k)) continue;
      auto t0 = t[ts[0]], t1 = t[ts[1]];
      const auto [p, q] = key_edge(k);
      while (!((t0[0] == p && t0[1] == q) || (t0[0] == q && t0[1] == p)))
        t0 = {t0[1], t0[2], t0[0]};
      const int a = t0[0], b = t0[1], c = t0[2];
      int d = -1;
      for (int v : t1)
        if (v != a && v != b) d = v;
      if (d < 0 || c == d || exists(edge_key(c, d))) continue;
      const Tensor3 mm = 0.25 * (m[a] + m[b] + m[c] + m[d]);
      // cos and sin of the angle at an apex: α + β > π, both in (0, π),
      // is sin(α + β) < 0, with no arc cosine.
      const auto angle = [&](int apex, int u, int v) {
        const Point3 e1 = sub(x[u], x[apex]), e2 = sub(x[v], x[apex]);
        const double cs =
            std::clamp(bilinear(mm, e1, e2) / std::sqrt(mm.quad(e1) * mm.quad(e2)), -1.0, 1.0);
        return std::array<double, 2>{cs, std::sqrt(1 - cs * cs)};
      };
      const std::array<int, 3> n0{c, a, d}, n1{d, b, c};
      if (by_valence) {
        const int before = deviation(a, 0) + deviation(b, 0) + deviation(c, 0) + deviation(d, 0);
        const int after = deviation(a, -1) + deviation(b, -1) + deviation(c, 1) + deviation(d, 1);
        if (after >= before) continue;
        if (std::min(quality(n0), quality(n1)) < 0.9 * std::min(quality(t0), quality(t[ts[1]])))
          continue;
      } else {
        const auto [ca, sa] = angle(c, a, b);
        const auto [cb, sb] = angle(d, a, b);
        if (sa * cb + ca * sb >= -1e-9) continue;
      }
      if (!valid(n0) || !valid(n1)) continue;
      const Point3 f0 = unit(cross(sub(x[a], x[c]), sub(x[d], x[c])));
      const Point3 f1 = unit(cross(sub(x[b], x[d]), sub(x[c], x[d])));
      if (dot(f0, f1) < 0.5) continue;
      t[ts[0]] = n0;
      t[ts[1]] = n1;
      locked[ts[0]] = locked[ts[1]] = 1;
      if (!made.erase(k)) removed.insert(k);
      made.insert(edge_key(c, d));
      --valence[a], --valence[b], ++valence[c], ++valence[d];
      ++flips;
    }
    if (report) report->flips += flips;
    if (flips > 0) stale = true;
    return flips;
  }

  /// Moves each vertex toward the metric-weighted mean of its neighbours
  /// (projected back), kept when its ring's worst quality does not drop.
  /// Only rings whose worst triangle is below `below`, when given.
  int smooth_pass(double below = INFINITY) {
    build();
    int moves = 0;
    for (int v = 0; v < static_cast<int>(x.size()); ++v) {
      if (!alive[v] || kind[v] == Corner || vtris[v].empty()) continue;
      double before = 1;
      for (int tr : vtris[v]) before = std::min(before, quality(t[tr]));
      if (before >= below) continue;
      const auto nb = neighbours(v);
      Point3 target{0, 0, 0};
      double wsum = 0;
      for (int w : nb) {
        if (kind[v] == Feature && !is_feature(edge_key(v, w))) continue;
        const double l = length(v, w), wt = l;  // longer edges pull harder
        target = add(target, scale(x[w], wt));
        wsum += wt;
      }
      if (wsum <= 0) continue;
      target = scale(target, 1 / wsum);
      const Point3 old = x[v], old_n = nrm[v];
      const Tensor3 old_m = m[v];
      place(v, add(scale(old, 0.5), scale(target, 0.5)));
      double after = 1;
      bool ok = true;
      for (int tr : vtris[v]) {
        if (!valid(t[tr])) {
          ok = false;
          break;
        }
        after = std::min(after, quality(t[tr]));
      }
      if (ok && after >= before) {
        ++moves;
      } else {
        x[v] = old;
        m[v] = old_m;
        nrm[v] = old_n;
      }
    }
    return moves;
  }

  /// Returns the triangles whose moved vertices made them invalid to the
  /// old positions of those vertices, until none is invalid.
  struct Saved {
    std::vector<Point3> x, n;
    std::vector<Tensor3> m;
  };
  Saved save() const { return {x, nrm, m}; }
  void restore(const Saved& s) { x = s.x, nrm = s.n, m = s.m; }
  int repair(const Saved& old) {
    int reverted = 0;
    for (bool again = true; again;) {
      again = false;
      for (int tr = 0; tr < static_cast<int>(t.size()); ++tr) {
        if (!t_alive[tr] || valid(t[tr])) continue;
        for (int v : t[tr])
          if (x[v] != old.x[v]) {
            x[v] = old.x[v];
            m[v] = old.m[v];
            nrm[v] = old.n[v];
            ++reverted;
            again = true;
          }
      }
    }
    return reverted;
  }

  /// Drops the dead vertices and triangles, renumbering the live ones in
  /// order: the passes and the ACVT loop over all indices, and after the
  /// first coarsening most of them are dead. Only while no sample owner
  /// refers to a vertex index.
  void compact_in_place() {
    std::vector<int> index(x.size(), -1);
    int n = 0;
    for (int v = 0; v < static_cast<int>(x.size()); ++v) {
      if (!alive[v]) continue;
      index[v] = n;
      x[n] = x[v], m[n] = m[v], nrm[n] = nrm[v], piece[n] = piece[v], kind[n] = kind[v];
      ++n;
    }
    for (auto* vec : {&x, &nrm}) vec->resize(n);
    m.resize(n), piece.resize(n), kind.resize(n);
    alive.assign(n, 1);
    redirect.assign(n, -1);
    std::size_t live = 0;
    for (std::size_t tr = 0; tr < t.size(); ++tr)
      if (t_alive[tr]) t[live++] = {index[t[tr][0]], index[t[tr][1]], index[t[tr][2]]};
    t.resize(live);
    t_alive.assign(live, 1);
    stale = true;
    std::unordered_set<std::uint64_t> f;
    for (const std::uint64_t k : feature) {
      const auto [a, b] = key_edge(k);
      f.insert(edge_key(index[a], index[b]));
    }
    feature.swap(f);
  }

  Surface compact() const {
    Surface s;
    std::vector<int> index(x.size(), -1);
    for (int v = 0; v < static_cast<int>(x.size()); ++v)
      if (alive[v]) index[v] = static_cast<int>(s.points.size()), s.points.push_back(x[v]);
    for (int tr = 0; tr < static_cast<int>(t.size()); ++tr)
      if (t_alive[tr]) {
        s.triangles.push_back({index[t[tr][0]], index[t[tr][1]], index[t[tr][2]]});
        s.refs.push_back(1);
      }
    return s;
  }
};

/// The reference triangulation of the restricted Voronoi regions: the
/// mesh's triangles split into 4 `levels` times (edge midpoints shared and
/// projected onto the surface), a metric tensor per reference vertex, and
/// per triangle the mean of its corners' tensors and the density √det M_T.
/// √det M_T makes the regions equidistribute metric area: for M = h⁻²I the
/// energy density ρ h⁻² |V|² is balanced when |V| ∝ h/√ρ, which is h² for
/// ρ = h⁻².
struct Reference {
  std::vector<Point3> p;
  std::vector<Tensor3> pm;
  std::vector<int> owner;  ///< nearest generator of each reference vertex
  std::vector<std::array<int, 3>> t;
  std::vector<Tensor3> tm;
  std::vector<double> rho;
  /// A whole triangle's mass ρ|T|, centroid and ρ|T| (1/12) Σ (q − c)ᵀM(q − c).
  std::vector<double> mass, spread;
  std::vector<Point3> centroid, half_normal;
};

Reference make_reference(const Work& work, int levels) {
  Reference r;
  std::vector<int> piece;  // each point's geometry piece, the hint for its edges' midpoints
  {
    std::vector<int> index(work.x.size(), -1);
    for (int tr = 0; tr < static_cast<int>(work.t.size()); ++tr) {
      if (!work.t_alive[tr]) continue;
      std::array<int, 3> t{};
      for (int k = 0; k < 3; ++k) {
        const int v = work.t[tr][k];
        int& i = index[v];
        if (i < 0) {
          i = static_cast<int>(r.p.size());
          r.p.push_back(work.x[v]);
          r.owner.push_back(v);
          piece.push_back(work.piece[v]);
        }
        t[k] = i;
      }
      r.t.push_back(t);
    }
  }
  for (int l = 0; l < levels; ++l) {
    std::unordered_map<std::uint64_t, int> mid;
    const auto midpoint = [&](int a, int b) {
      const auto [it, inserted] = mid.emplace(edge_key(a, b), 0);
      if (inserted) {
        it->second = static_cast<int>(r.p.size());
        Point3 n;
        int hint = piece[a];
        r.p.push_back(work.geo.project(scale(add(r.p[a], r.p[b]), 0.5), &n, &hint));
        r.owner.push_back(r.owner[a]);
        piece.push_back(hint);
      }
      return it->second;
    };
    std::vector<std::array<int, 3>> finer;
    finer.reserve(4 * r.t.size());
    for (const auto& [a, b, c] : r.t) {
      const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      finer.insert(finer.end(), {{a, ab, ca}, {ab, b, bc}, {ca, bc, c}, {ab, bc, ca}});
    }
    r.t.swap(finer);
  }
  r.pm.resize(r.p.size());
  for (std::size_t v = 0; v < r.p.size(); ++v) r.pm[v] = work.metric_at(r.p[v]);
  r.tm.reserve(r.t.size());
  for (const auto& [a, b, c] : r.t) {
    const Tensor3 m = (1.0 / 3) * (r.pm[a] + r.pm[b] + r.pm[c]);
    r.tm.push_back(m);
    const Point3 n = cross(sub(r.p[b], r.p[a]), sub(r.p[c], r.p[a]));
    r.rho.push_back(tangent_density(m, unit(n)));
    r.half_normal.push_back(scale(unit(n), 0.5));
    const Point3 g = scale(add(add(r.p[a], r.p[b]), r.p[c]), 1.0 / 3);
    const double w = r.rho.back() * 0.5 * norm(n);
    r.mass.push_back(w);
    r.centroid.push_back(g);
    r.spread.push_back(
        w * (m.quad(sub(r.p[a], g)) + m.quad(sub(r.p[b], g)) + m.quad(sub(r.p[c], g))) / 12);
  }
  return r;
}

/// Mass, first moment and energy of a flat polygon about z in a constant
/// metric (exact: a fan of triangles, each with its centroid and its
/// covariance (1/12) Σ (q − c)(q − c)ᵀ).
struct Moments {
  double mass = 0, energy = 0;
  Point3 first{0, 0, 0};
};
/// `half_normal`: the polygon's plane's unit normal times ½, so that a fan
/// triangle's area is a dot product.
void add_polygon(const Point3* q, int n, const Tensor3& m, double rho, const Point3& half_normal,
                 const Point3& z, Moments* out) {
  for (int i = 1; i + 1 < n; ++i) {
    const Point3 &a = q[0], &b = q[i], &c = q[i + 1];
    const double area = dot(cross(sub(b, a), sub(c, a)), half_normal);
    if (area <= 0) continue;
    const Point3 g = scale(add(add(a, b), c), 1.0 / 3);
    const double spread = (m.quad(sub(a, g)) + m.quad(sub(b, g)) + m.quad(sub(c, g))) / 12;
    const double w = rho * area;
    out->mass += w;
    out->first = add(out->first, scale(g, w));
    out->energy += w * (m.quad(sub(g, z)) + spread);
  }
}

/// The energy of a piece about y from its moments about z: ∫ q(x − y) =
/// E(z) + 2 (z − y)ᵀM (F − m z) + m q(z − y).
double energy_about(const Moments& s, const Point3& z, const Point3& y, const Tensor3& m) {
  const Point3 d = sub(z, y);
  return s.energy + 2 * bilinear(m, d, sub(s.first, scale(z, s.mass))) + s.mass * m.quad(d);
}

class Acvt {
 public:
  Acvt(Work& w, Reference& r) : w_(w), r_(r) {}

  void refresh_graph() {
    w_.build();
    nb_.assign(w_.x.size(), {});
    for (int v = 0; v < static_cast<int>(w_.x.size()); ++v)
      if (w_.alive[v]) nb_[v] = w_.neighbours(v);
    for (int& o : r_.owner)
      while (!w_.alive[o]) o = w_.redirect[o];
  }

  double assign() {
    r_.owner = detail::assign_samples(r_.p, r_.pm, w_.x, nb_, std::move(r_.owner));
    return energy_and_moments();
  }

  /// E, and per generator A = Σ ρ|·| M and B = Σ ρ|·| M x (for gradients
  /// and centroids). A reference triangle whose corners have one owner
  /// belongs to it; one whose corners have two or three is clipped by their
  /// metric bisectors (planes, in the triangle's constant metric) and each
  /// part integrated exactly.
  double energy_and_moments() {
    const std::size_t n = w_.x.size();
    a_.assign(n, Tensor3{0, 0, 0, 0, 0, 0});
    b_.assign(n, Point3{0, 0, 0});
    double e = 0;
    const auto commit = [&](int g, const Tensor3& m, const Moments& mo) {
      e += mo.energy;
      a_[g] = a_[g] + mo.mass * m;
      b_[g] = add(b_[g], mul(m, mo.first));
    };
    for (std::size_t i = 0; i < r_.t.size(); ++i) {
      const auto& tri = r_.t[i];
      const Tensor3& m = r_.tm[i];
      const std::array<int, 3> o{r_.owner[tri[0]], r_.owner[tri[1]], r_.owner[tri[2]]};
      const Point3 corner[3] = {r_.p[tri[0]], r_.p[tri[1]], r_.p[tri[2]]};
      if (o[0] == o[1] && o[1] == o[2]) {
        const double w = r_.mass[i];
        e += w * m.quad(sub(r_.centroid[i], w_.x[o[0]])) + r_.spread[i];
        a_[o[0]] = a_[o[0]] + w * m;
        b_[o[0]] = add(b_[o[0]], mul(m, scale(r_.centroid[i], w)));
        continue;
      }
      std::array<int, 3> g = o;
      std::sort(g.begin(), g.end());
      const int ng = static_cast<int>(std::unique(g.begin(), g.end()) - g.begin());
      if (ng == 2) {
        // One bisector plane: both sides in one sweep.
        const Point3 &z = w_.x[g[0]], &y = w_.x[g[1]];
        const Point3 dir = scale(mul(m, sub(y, z)), 2.0);
        const double rhs = m.quad(y) - m.quad(z);
        Point3 lo[4], hi[4];
        int nl = 0, nh = 0;
        for (int j = 0; j < 3; ++j) {
          const Point3 &u = corner[j], &v = corner[(j + 1) % 3];
          const double su = dot(dir, u) - rhs, sv = dot(dir, v) - rhs;
          (su <= 0 ? lo[nl++] : hi[nh++]) = u;
          if ((su <= 0) != (sv <= 0)) {
            const Point3 x = add(u, scale(sub(v, u), su / (su - sv)));
            lo[nl++] = x;
            hi[nh++] = x;
          }
        }
        // Only the side with fewer corners is integrated (a triangle, most
        // often); the other is the whole triangle less it.
        const bool low_small = nl <= nh;
        const Point3 &zs = low_small ? z : y, &zb = low_small ? y : z;
        Moments small;
        add_polygon(low_small ? lo : hi, low_small ? nl : nh, m, r_.rho[i], r_.half_normal[i], zs,
                    &small);
        commit(low_small ? g[0] : g[1], m, small);
        commit(low_small ? g[1] : g[0], m, rest(i, m, zb, {{&small, &zs}}));
        continue;
      }
      // Two regions clipped and integrated; the third is the rest.
      Moments part[2];
      for (int k = 0; k < 2; ++k) {
        Point3 poly[9], next[9];
        int np = 3;
        std::copy(corner, corner + 3, poly);
        const Point3& z = w_.x[g[k]];
        for (int h = 0; h < ng && np > 0; ++h) {
          if (h == k) continue;
          // (x − z)ᵀM(x − z) ≤ (x − y)ᵀM(x − y)  ⇔  2 xᵀM(y − z) ≤ yᵀMy − zᵀMz.
          const Point3& y = w_.x[g[h]];
          const Point3 dir = scale(mul(m, sub(y, z)), 2.0);
          const double rhs = m.quad(y) - m.quad(z);
          const auto side = [&](const Point3& x) { return dot(dir, x) - rhs; };
          int nn = 0;
          for (int j = 0; j < np; ++j) {
            const Point3 &u = poly[j], &v = poly[(j + 1) % np];
            const double su = side(u), sv = side(v);
            if (su <= 0) next[nn++] = u;
            if ((su < 0) != (sv < 0) && su != sv)
              next[nn++] = add(u, scale(sub(v, u), su / (su - sv)));
          }
          np = nn;
          std::copy(next, next + nn, poly);
        }
        if (np >= 3) add_polygon(poly, np, m, r_.rho[i], r_.half_normal[i], z, &part[k]);
        commit(g[k], m, part[k]);
      }
      commit(g[2], m, rest(i, m, w_.x[g[2]], {{&part[0], &w_.x[g[0]]}, {&part[1], &w_.x[g[1]]}}));
    }
    return e;
  }

  /// Reference triangle i less some of its pieces (each with the point its
  /// energy is about), as a piece about y.
  Moments rest(std::size_t i, const Tensor3& m, const Point3& y,
               std::initializer_list<std::pair<const Moments*, const Point3*>> pieces) const {
    const double w = r_.mass[i];
    Moments out;
    out.mass = w;
    out.first = scale(r_.centroid[i], w);
    out.energy = w * m.quad(sub(r_.centroid[i], y)) + r_.spread[i];
    for (const auto& [s, z] : pieces) {
      out.mass -= s->mass;
      out.first = sub(out.first, s->first);
      out.energy -= energy_about(*s, *z, y, m);
    }
    return out;
  }

  bool movable(int v) const { return w_.alive[v] && w_.kind[v] != Corner && a_[v].m11 > 0; }

  /// The direction a vertex may move in: the tangent plane, or the feature
  /// curve's tangent.
  Point3 tangent(int v, const Point3& d) const {
    if (w_.kind[v] == Feature) {
      const Point3 f = feature_tangent(v);
      return scale(f, dot(d, f));
    }
    const Point3& n = w_.nrm[v];
    return sub(d, scale(n, dot(d, n)));
  }

  Point3 feature_tangent(int v) const {
    std::vector<int> ends;
    for (int u : nb_[v])
      if (w_.is_feature(edge_key(u, v))) ends.push_back(u);
    if (ends.size() != 2) return {0, 0, 0};
    return unit(sub(w_.x[ends[1]], w_.x[ends[0]]));
  }

  /// One Lloyd step: every generator to its region's metric centroid
  /// (A⁻¹ B), projected; moves that would invert a triangle are undone.
  void lloyd_step(SurfMeshReport* r) {
    const auto old = w_.save();
    for (int v = 0; v < static_cast<int>(w_.x.size()); ++v) {
      if (!movable(v)) continue;
      const Point3 c = solve3(a_[v], b_[v]);
      w_.place(v, add(w_.x[v], tangent(v, sub(c, w_.x[v]))));
      if (r) ++r->moves;
    }
    const int rejected = w_.repair(old);
    if (r) r->rejected_moves += rejected;
  }

  std::vector<Point3> gradient() const {
    std::vector<Point3> g(w_.x.size(), Point3{0, 0, 0});
    for (int v = 0; v < static_cast<int>(w_.x.size()); ++v)
      if (movable(v)) g[v] = tangent(v, scale(sub(mul(a_[v], w_.x[v]), b_[v]), 2.0));
    return g;
  }
  Point3 precondition(int v, const Point3& g) const {
    return movable(v) ? tangent(v, scale(solve3(a_[v], g), 0.5)) : Point3{0, 0, 0};
  }

  const std::vector<Tensor3>& a() const { return a_; }

 private:
  Work& w_;
  Reference& r_;
  std::vector<std::vector<int>> nb_;
  std::vector<Tensor3> a_;
  std::vector<Point3> b_;
};

double dot_all(const std::vector<Point3>& a, const std::vector<Point3>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += dot(a[i], b[i]);
  return s;
}

/// ACVT iterations by Lloyd or by L-BFGS on the same energy (preconditioned
/// by the per-generator blocks (2A)⁻¹, so that its first step is Lloyd's),
/// with metric-Delaunay flips every iteration (Lloyd) or every second (L-BFGS).
void optimize(Work& work, Reference& samples, SurfMeshOptions::Method method, int iterations,
              SurfMeshReport* r) {
  Acvt acvt(work, samples);
  acvt.refresh_graph();
  double e = acvt.assign();
  if (r) r->energy.push_back(e);
  struct Pair {
    std::vector<Point3> s, y;
    double rho;
  };
  std::deque<Pair> history;
  for (int it = 0; it < iterations; ++it) {
    if (method == SurfMeshOptions::Method::Lloyd) {
      acvt.lloyd_step(r);
      work.flip_pass();
      acvt.refresh_graph();
      e = acvt.assign();
    } else {
      const auto g = acvt.gradient();
      // Two-loop recursion.
      std::vector<Point3> q = g;
      std::vector<double> alpha(history.size());
      for (int k = static_cast<int>(history.size()) - 1; k >= 0; --k) {
        alpha[k] = history[k].rho * dot_all(history[k].s, q);
        for (std::size_t i = 0; i < q.size(); ++i)
          q[i] = sub(q[i], scale(history[k].y[i], alpha[k]));
      }
      for (std::size_t i = 0; i < q.size(); ++i)
        q[i] = acvt.precondition(static_cast<int>(i), q[i]);
      for (std::size_t k = 0; k < history.size(); ++k) {
        const double beta = history[k].rho * dot_all(history[k].y, q);
        for (std::size_t i = 0; i < q.size(); ++i)
          q[i] = add(q[i], scale(history[k].s[i], alpha[k] - beta));
      }
      std::vector<Point3> d(q.size());
      for (std::size_t i = 0; i < q.size(); ++i)
        d[i] = acvt.movable(static_cast<int>(i))
                   ? acvt.tangent(static_cast<int>(i), scale(q[i], -1))
                   : Point3{0, 0, 0};
      double slope = dot_all(g, d);
      if (!(slope < 0)) {
        history.clear();
        for (std::size_t i = 0; i < d.size(); ++i)
          d[i] = scale(acvt.precondition(static_cast<int>(i), g[i]), -1);
        slope = dot_all(g, d);
      }
      const auto old = work.save();
      const auto& old_x = old.x;
      double step = 1, e_new = e;
      bool accepted = false;
      for (int ls = 0; ls < 6 && !accepted; ++ls, step *= 0.5) {
        for (std::size_t v = 0; v < work.x.size(); ++v) {
          if (!acvt.movable(static_cast<int>(v))) continue;
          work.place(static_cast<int>(v), add(old_x[v], scale(d[v], step)));
        }
        e_new = acvt.assign();
        accepted = e_new <= e + 1e-4 * step * slope;
      }
      if (!accepted) {
        work.restore(old);
        acvt.assign();
        history.clear();
        acvt.lloyd_step(r);
      } else if (r) {
        r->moves += static_cast<long>(std::count_if(d.begin(), d.end(), [](const Point3& v) {
          return v != Point3{0, 0, 0};
        }));
      }
      // The accepted trial's assignment and moments stand unless vertices
      // moved since (a Lloyd fallback, a repair). Flips change the graph,
      // not the nearest generators.
      bool moved = !accepted;
      if (work.repair(old) > 0) history.clear(), moved = true;
      if (it % 2 == 1 || it + 1 == iterations) {
        work.flip_pass();
        acvt.refresh_graph();
      }
      e = moved ? acvt.assign() : e_new;
      const auto g_new = acvt.gradient();
      Pair p{std::vector<Point3>(work.x.size()), std::vector<Point3>(work.x.size()), 0};
      for (std::size_t i = 0; i < work.x.size(); ++i) {
        p.s[i] = sub(work.x[i], old_x[i]);
        p.y[i] = sub(g_new[i], g[i]);
      }
      const double sy = dot_all(p.s, p.y);
      if (sy > 1e-12 * std::sqrt(dot_all(p.s, p.s) * dot_all(p.y, p.y)) && sy > 0) {
        p.rho = 1 / sy;
        history.push_back(std::move(p));
        if (history.size() > 7) history.pop_front();
      }
    }
    if (r) r->energy.push_back(e);
  }
}

/// Metric complexity of the mesh: Σ |T| √det M_T at the centroids.
double surface_complexity(const Work& w) {
  double c = 0;
  for (int tr = 0; tr < static_cast<int>(w.t.size()); ++tr) {
    if (!w.t_alive[tr]) continue;
    const auto& a = w.x[w.t[tr][0]];
    const auto& b = w.x[w.t[tr][1]];
    const auto& d = w.x[w.t[tr][2]];
    const Tensor3 mm = (1.0 / 3) * (w.m[w.t[tr][0]] + w.m[w.t[tr][1]] + w.m[w.t[tr][2]]);
    c += metric_area(mm, sub(b, a), sub(d, a));
  }
  return c;
}

/// Vertices of a unit mesh of complexity C: C over the unit equilateral
/// triangle's area √3/4 gives the triangles, half of them the vertices.
double expected_surface_vertices(double complexity) { return 2 * complexity / std::sqrt(3.0); }

}  // namespace

namespace detail {

std::vector<int> assign_samples(const std::vector<Point3>& samples,
                                const std::vector<Tensor3>& metrics,
                                const std::vector<Point3>& generators,
                                const std::vector<std::vector<int>>& neighbours,
                                std::vector<int> start) {
  // A greedy walk on the mesh's vertex graph: on a Delaunay graph the walk
  // toward a point ends at its nearest generator, and the ACVT's graph is
  // metric-Delaunay; each walk starts from the sample's last owner, one or
  // two steps away.
  for (std::size_t i = 0; i < samples.size(); ++i) {
    int g = start[i];
    double best = metrics[i].quad(sub(samples[i], generators[g]));
    for (bool moved = true; moved;) {
      moved = false;
      for (int v : neighbours[g]) {
        const double d = metrics[i].quad(sub(samples[i], generators[v]));
        if (d < best) best = d, g = v, moved = true;
      }
    }
    start[i] = g;
  }
  return start;
}

}  // namespace detail

Surface surfmesh(const SurfaceGeometry& geometry, const MetricFunction3& metric,
                 const SurfMeshOptions& options, SurfMeshReport* report) {
  using Clock = std::chrono::steady_clock;
  SurfMeshReport local;
  SurfMeshReport& r = report ? *report : local;
  r = SurfMeshReport{};
  auto phase_start = Clock::now();
  const auto phase = [&](const std::string& name) {
    const auto now = Clock::now();
    r.times.push_back({name, std::chrono::duration<double>(now - phase_start).count()});
    phase_start = now;
    if (options.progress) options.progress(name);
  };
  const auto box = geometry.box();
  const double diagonal = std::hypot(box[1] - box[0], box[3] - box[2], box[5] - box[4]);
  FeaturedSurface start = geometry.initial(diagonal / 10);
  Work w(geometry, metric);
  w.report = &r;
  {
    std::vector<char> k(start.surface.points.size(), Free);
    for (const auto& e : start.features) k[e[0]] = k[e[1]] = Feature;
    for (int c : start.corners) k[c] = Corner;
    for (std::size_t v = 0; v < start.surface.points.size(); ++v) {
      const Point3& p = start.surface.points[v];
      if (start.pieces.empty()) {
        w.add_vertex(p, k[v], geometry.normal(p));
      } else {  // the vertex on its own piece: a walk of one step, not a tree search
        Point3 n;
        int hint = start.pieces[v];
        const Point3 q = geometry.project(p, &n, &hint);
        w.piece[w.add_vertex(q, k[v], n)] = hint;
      }
    }
    for (const auto& tr : start.surface.triangles) w.add_triangle(tr);
    for (const auto& e : start.features) w.feature.insert(edge_key(e[0], e[1]));
  }
  r.initial_vertices = w.n_alive();
  for (std::size_t v = 0; v < w.m.size(); ++v) {
    const Tensor3& q = w.m[v];
    COADAPT_CHECK(is_spd(q), "the metric at (", w.x[v][0], ", ", w.x[v][1], ", ", w.x[v][2],
                  ") is not symmetric positive definite: (", q.m11, ", ", q.m12, ", ", q.m13, ", ",
                  q.m22, ", ", q.m23, ", ", q.m33, ")");
  }
  phase("initial");
  const auto scale_to = [&](double target) {
    // C(αM) = α C(M) on a surface: √det of the 2×2 tangent metric scales by α.
    const double c = surface_complexity(w);
    w.rescale(w.metric_scale * target / expected_surface_vertices(c));
  };
  if (options.vertices > 0) scale_to(options.vertices);
  {
    const double expected = expected_surface_vertices(surface_complexity(w));
    COADAPT_CHECK(expected <= options.max_vertices, "the metric asks for about ",
                  std::llround(expected), " vertices, more than the limit of ",
                  options.max_vertices, " (a size far finer than intended?)");
  }
  const auto remesh_passes = [&](int max_passes) {
    for (int pass = 0; pass < max_passes; ++pass) {
      // Botsch & Kobbelt's band [4/5, 4/3], inside the unit band [1/√2, √2]:
      // collapsing only below 1/√2 would leave the mean edge near 0.9 and
      // 20 % too many vertices.
      const int s = w.split_pass(4.0 / 3);
      const int c = w.collapse_pass(0.8, 1 << 30, 4.0 / 3);
      // Flips and smoothing pay once the count has nearly settled; while
      // whole regions are still being coarsened or refined they work on
      // vertices about to go.
      const bool settling = s + c < w.n_alive() / 10;
      if (settling) w.flip_pass(true);
      w.flip_pass();
      // Smoothing pays once the count has settled; while whole regions are
      // still being coarsened or refined it moves vertices about to go.
      if (s + c < w.n_alive() / 20) w.smooth_pass();
      if (options.progress) {
        std::ostringstream o;
        o << "remesh pass " << pass + 1 << ": " << w.n_alive() << " vertices, " << s << " splits, "
          << c << " collapses";
        options.progress(o.str());
      }
      COADAPT_CHECK(w.n_alive() <= options.max_vertices, "the mesh passed ", w.n_alive(),
                    " vertices, more than the limit of ", options.max_vertices,
                    " (a metric that grows without bound?)");
      w.compact_in_place();
      if (s + c <= w.n_alive() / 100) break;
    }
  };
  remesh_passes(30);
  if (options.vertices > 0) {
    // The complexity on the first mesh under-samples a sharp metric: once
    // more on the adapted one.
    scale_to(options.vertices);
    remesh_passes(10);
  }
  // The count a unit mesh of the metric has: the passes leave edges a
  // little short of 1 on average, which ACVT cannot change without the
  // count changing.
  const int target =
      options.vertices > 0
          ? options.vertices
          : std::max(
                4, static_cast<int>(std::lround(expected_surface_vertices(surface_complexity(w)))));
  const auto adjust_count = [&] {
    // Single splits of the longest edges or collapses of the shortest, at
    // most the missing count per pass.
    for (int guard = 0; guard < 50 && w.n_alive() != target; ++guard) {
      const int before = w.n_alive(), need = std::abs(target - before);
      if (before < target)
        w.split_pass(0, need);
      else  // the optimisation that follows evens out the longer edges this leaves
        w.collapse_pass(INFINITY, need, 1.7);
      if (w.n_alive() == before) break;
    }
    for (int f = 0; f < 4 && w.flip_pass() > 0; ++f) {
    }
  };
  adjust_count();
  w.compact_in_place();
  phase("remesh");
  // A closed surface has two triangles per vertex, each split into 4^l.
  int levels = 0;
  while (2 << (2 * levels) < options.samples_per_vertex) ++levels;
  Reference samples = make_reference(w, levels);
  r.reference_triangles = static_cast<int>(samples.t.size());
  phase("reference");
  optimize(w, samples, options.method, options.acvt_iterations, &r);
  phase("acvt");
  // The optimisation moves lengths off [1/√2, √2] at the margins: one more
  // pass, the count again, then a short optimisation.
  for (int round = 0; round < 2; ++round) {
    const int s = w.split_pass(kSqrt2), c = w.collapse_pass(1 / kSqrt2);
    if (options.vertices > 0) adjust_count();
    if (s + c == 0 && w.n_alive() == target) break;
    optimize(w, samples, options.method, 3, &r);
    // A second round only when the first left many edges off the band.
    if (s + c < w.n_alive() / 200) break;
  }
  if (options.vertices <= 0 && w.split_pass(kSqrt2) > 0) w.flip_pass();
  // The last iterations can pinch a few triangles where the metric turns
  // fast (a chordal metric where a curvature crosses zero): collapses of
  // the short edges the moves left, metric-Delaunay flips, and smoothing of
  // the rings with a triangle below 0.7 (a move kept only when its ring's
  // worst triangle does not get worse).
  for (int round = 0; round < 3; ++round) {
    const int c = options.vertices > 0 ? 0 : w.collapse_pass(1 / kSqrt2);
    const int f = w.flip_pass();
    const int s = w.smooth_pass(0.7);
    if (c + f + s == 0) break;
  }
  COADAPT_CHECK(options.vertices <= 0 || w.n_alive() == options.vertices, "--vertices ",
                options.vertices, ": the mesh stops at ", w.n_alive(),
                " vertices (no split or collapse left keeps it valid: too few for this surface, "
                "or too many for its metric)");
  phase("finish");
  Surface out = w.compact();
  r.metric_scale = w.metric_scale;
  const double ms = w.metric_scale;
  if (options.measure) {
    r.quality = measure_surface(out, geometry, [&](const Point3& p) { return ms * metric(p); });
    phase("measure");
  }
  return out;
}

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangle = K::Triangle_3;
using TriIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, TriIterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

int find(std::vector<int>& parent, int v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}
}  // namespace

SurfMeshQuality measure_surface(const Surface& s, const SurfaceGeometry& geometry,
                                const MetricFunction3& metric) {
  SurfMeshQuality q;
  const auto& p = s.points;
  q.vertices = static_cast<int>(p.size());
  q.triangles = static_cast<int>(s.triangles.size());
  std::vector<Tensor3> m(p.size());
  for (std::size_t v = 0; v < p.size(); ++v) m[v] = metric(p[v]);
  std::unordered_map<std::uint64_t, std::vector<int>> edges;
  for (int t = 0; t < q.triangles; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = s.triangles[t][k], b = s.triangles[t][(k + 1) % 3];
      edges[edge_key(a, b)].push_back(a < b ? 1 : -1);
    }
  q.edges = static_cast<int>(edges.size());
  q.manifold = q.oriented = q.closed = true;
  std::vector<int> parent(p.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<int> bparent(p.size());
  std::iota(bparent.begin(), bparent.end(), 0);
  std::vector<char> on_boundary(p.size(), 0);
  int boundary_edges = 0, unit = 0;
  double lsum = 0;
  q.length_min = INFINITY;
  for (const auto& [k, dirs] : edges) {
    const auto [a, b] = key_edge(k);
    parent[find(parent, a)] = find(parent, b);
    if (dirs.size() > 2) q.manifold = false;
    if (dirs.size() == 2 && dirs[0] == dirs[1]) q.oriented = false;
    if (dirs.size() == 1) {
      q.closed = false;
      ++boundary_edges;
      on_boundary[a] = on_boundary[b] = 1;
      bparent[find(bparent, a)] = find(bparent, b);
    }
    const double l = edge_length(p[a], p[b], m[a], m[b]);
    unit += l >= 1 / kSqrt2 && l <= kSqrt2;
    lsum += l;
    q.length_min = std::min(q.length_min, l);
    q.length_max = std::max(q.length_max, l);
  }
  for (int v = 0; v < q.vertices; ++v) {
    q.components += find(parent, v) == v;
    q.boundary_loops += on_boundary[v] && find(bparent, v) == v;
  }
  const int chi = q.vertices - q.edges + q.triangles;
  q.genus = (2 * q.components - chi - q.boundary_loops) / 2;
  q.unit_edge_share = q.edges ? static_cast<double>(unit) / q.edges : 0;
  q.length_mean = q.edges ? lsum / q.edges : 0;
  q.quality_min = 1;
  q.angle_min_deg = 180;
  double qsum = 0;
  std::vector<Triangle> tris;
  for (const auto& t : s.triangles) {
    const double qt = triangle_quality(p[t[0]], p[t[1]], p[t[2]], m[t[0]], m[t[1]], m[t[2]]);
    q.quality_min = std::min(q.quality_min, qt);
    qsum += qt;
    for (int k = 0; k < 3; ++k) {
      const Point3 e1 = sub(p[t[(k + 1) % 3]], p[t[k]]), e2 = sub(p[t[(k + 2) % 3]], p[t[k]]);
      const double c = dot(e1, e2) / (norm(e1) * norm(e2));
      q.angle_min_deg = std::min(q.angle_min_deg, std::acos(std::clamp(c, -1.0, 1.0)) * 180 / M_PI);
    }
    const Tensor3 mm = (1.0 / 3) * (m[t[0]] + m[t[1]] + m[t[2]]);
    q.complexity += metric_area(mm, sub(p[t[1]], p[t[0]]), sub(p[t[2]], p[t[0]]));
    tris.emplace_back(K::Point_3(p[t[0]][0], p[t[0]][1], p[t[0]][2]),
                      K::Point_3(p[t[1]][0], p[t[1]][1], p[t[1]][2]),
                      K::Point_3(p[t[2]][0], p[t[2]][1], p[t[2]][2]));
  }
  q.quality_mean = q.triangles ? qsum / q.triangles : 0;
  q.expected_vertices = expected_surface_vertices(q.complexity);
  // Hausdorff distance both ways: points of the mesh (edge midpoints and
  // centroids, where a flat triangle is farthest from a convex piece) to the surface, and points
  // of the surface (a fine first triangulation of it) to the mesh.
  const auto box = geometry.box();
  const double diagonal = std::hypot(box[1] - box[0], box[3] - box[2], box[5] - box[4]);
  double h = 0;
  // The centroid is projected by the tree, the midpoints by walks from its
  // piece, half an edge away: a walk from a far hint could stop at a local
  // minimum (a coin's other face), and this would overstate the distance.
  for (const auto& t : s.triangles) {
    int hint = -1;
    for (const auto& bc : {std::array<double, 3>{1.0 / 3, 1.0 / 3, 1.0 / 3}, {0.5, 0.5, 0}}) {
      for (int rot = 0; rot < (bc[0] == bc[1] && bc[1] == bc[2] ? 1 : 3); ++rot) {
        Point3 x{0, 0, 0}, n;
        for (int k = 0; k < 3; ++k) x = add(x, scale(p[t[(k + rot) % 3]], bc[k]));
        h = std::max(h, norm(sub(x, geometry.project(x, &n, &hint))));
      }
    }
  }
  if (!tris.empty()) {
    Tree tree(tris.begin(), tris.end());
    tree.accelerate_distance_queries();
    const FeaturedSurface fine = geometry.initial(diagonal / 40);
    for (const auto& x : fine.surface.points)
      h = std::max(h, std::sqrt(tree.squared_distance(K::Point_3(x[0], x[1], x[2]))));
  }
  q.hausdorff = h / diagonal;
  return q;
}

}  // namespace coadapt
