// The tetrahedral metric remesher: split, collapse, edge removal, face swap
// and smoothing on a vertex → tetrahedra adjacency, every change checked
// with CGAL's exact orientation.
#include "coadapt/mesh/remesh3.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <unordered_map>
#include <unordered_set>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/tetmesh.hpp"

namespace coadapt {

namespace {

constexpr double kLong = 1.4142135623730951;   // √2
constexpr double kShort = 0.7071067811865476;  // 1/√2
constexpr double kCollapseLongest = 1.5;       // the longest edge a collapse may make
// … and when matching an exact count, in the rounds after the first
// collapses run out: near unit edges every collapse makes one longer than
// 1.5, and a few such edges are the price of the count.
constexpr double kCountLongest[] = {kCollapseLongest, 1.8, 2.2};
// Thresholds on the cubed quality the remesher works with internally.
constexpr double kCollapseFloor = 0.25 * 0.25 * 0.25;  // a collapse may not go below q = 0.25 …
constexpr double kSwapBelow = 0.6 * 0.6 * 0.6;         // swaps are tried on q < 0.6
constexpr double kGain = 1.02 * 1.02 * 1.02;           // and must raise the minimum by 2 %
constexpr double kSmoothAbove = 0.85 * 0.85 * 0.85;    // balls with q ≥ 0.85 are not smoothed

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

struct FaceKey {
  std::array<int, 3> v;
  explicit FaceKey(int a, int b, int c) : v{a, b, c} { std::sort(v.begin(), v.end()); }
  bool operator==(const FaceKey& o) const { return v == o.v; }
};
struct FaceHash {
  std::size_t operator()(const FaceKey& k) const {
    std::uint64_t h = static_cast<std::uint32_t>(k.v[0]);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(k.v[1]);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(k.v[2]);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

Point3 sub(const Point3& a, const Point3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Point3 unit(const Point3& a) {
  const double n = std::sqrt(dot(a, a));
  return n > 0 ? Point3{a[0] / n, a[1] / n, a[2] / n} : a;
}

enum Kind : char { Interior = 0, Surface = 1, Ridge = 2, Corner = 3 };

class Remesher3 {
 public:
  Remesher3(const VolumeMesh& in, const MetricFunction3& metric, const Remesh3Options& o)
      : metric_(metric), o_(o) {
    P_ = in.points;
    M_.reserve(P_.size());
    for (const auto& p : P_) M_.push_back(eval(p));
    T_ = in.tetrahedra;
    region_ = in.tetrahedron_regions;
    region_.resize(T_.size(), 0);
    dead_.assign(T_.size(), 0);
    Q_.reserve(T_.size());
    for (const auto& t : T_) Q_.push_back(quality(t));
    VT_.resize(P_.size());
    for (int t = 0; t < static_cast<int>(T_.size()); ++t)
      for (const int v : T_[t]) VT_[v].push_back(t);
    if (!in.triangles.empty()) {
      for (int f = 0; f < in.n_triangles(); ++f) {
        const auto& F = in.triangles[f];
        bface_[FaceKey(F[0], F[1], F[2])] = in.triangle_markers[f];
      }
    } else {
      // The hull: faces of one tetrahedron.
      std::unordered_map<FaceKey, int, FaceHash> count;
      for (const auto& t : T_)
        for (int i = 0; i < 4; ++i)
          ++count[FaceKey(t[(i + 1) % 4], t[(i + 2) % 4], t[(i + 3) % 4])];
      for (const auto& [k, n] : count)
        if (n == 1) bface_[k] = 0;
    }
    classify();
  }

  void run(Remesh3Report& r) {
    for (int pass = 0; pass < o_.passes; ++pass) {
      const int s = split_pass(), c = collapse_pass();
      const int w = swap_pass();
      int m = 0;
      for (int k = 0; k < o_.smooth_sweeps; ++k) m += smooth_pass();
      r.splits += s;
      r.collapses += c;
      r.swaps += w;
      r.moves += m;
      r.passes = pass + 1;
      if (o_.progress)
        o_.progress(detail::concat("remesh3 pass ", pass + 1, ": ", s, " splits, ", c,
                                   " collapses, ", w, " swaps, ", m, " moves"));
      // Done when the sizes have settled: splits and collapses touch a few
      // per thousand vertices (near a fine feature they trade forever).
      long long alive = 0;
      for (const auto& l : VT_) alive += !l.empty();
      if (s + c <= 0.003 * alive) break;
    }
    if (o_.exact_vertices > 0) r.count_adjustment = adjust_count(o_.exact_vertices);
    // Quality rounds once the sizes are right.
    for (int k = 0; k < 2; ++k) {
      r.swaps += swap_pass();
      r.moves += smooth_pass();
    }
  }

  VolumeMesh output() const {
    VolumeMesh m;
    std::vector<int> id(P_.size(), -1);
    for (std::size_t t = 0; t < T_.size(); ++t) {
      if (dead_[t]) continue;
      for (const int v : T_[t])
        if (id[v] < 0) {
          id[v] = m.n_vertices();
          m.points.push_back(P_[v]);
        }
      m.tetrahedra.push_back({id[T_[t][0]], id[T_[t][1]], id[T_[t][2]], id[T_[t][3]]});
      m.tetrahedron_regions.push_back(region_[t]);
    }
    m.vertex_refs.assign(m.points.size(), 0);
    // Boundary triangles in a fixed order (the map's is not deterministic).
    std::vector<std::pair<std::array<int, 3>, int>> faces;
    faces.reserve(bface_.size());
    for (const auto& [k, marker] : bface_)
      faces.push_back({{id[k.v[0]], id[k.v[1]], id[k.v[2]]}, marker});
    std::sort(faces.begin(), faces.end());
    for (const auto& [f, marker] : faces) {
      m.triangles.push_back(f);
      m.triangle_markers.push_back(marker);
    }
    for (std::size_t v = 0; v < P_.size(); ++v)
      if (id[v] >= 0 && kind_[v] == Corner) m.corners.push_back(id[v]);
    std::sort(m.corners.begin(), m.corners.end());
    return m;
  }

 private:
  Tensor3 eval(const Point3& p) const {
    const Tensor3 t = metric_(p);
    COADAPT_CHECK(is_spd(t), "metric at (", p[0], ", ", p[1], ", ", p[2],
                  "): the tensor is not symmetric positive definite and finite");
    return t;
  }
  double length(int a, int b) const { return edge_length(P_[a], P_[b], M_[a], M_[b]); }
  /// The cube of `metric_quality` (monotone in it, without its cube root
  /// and square roots, the costliest part of the quality): 15552 V² det M̄ / (Σ ℓ²)³.
  double quality(const std::array<int, 4>& t) const {
    const Point3 &a = P_[t[0]], &b = P_[t[1]], &c = P_[t[2]], &d = P_[t[3]];
    const Tensor3 m = ((M_[t[0]] + M_[t[1]]) + M_[t[2]]) + M_[t[3]];  // 4 M̄: ratio-invariant
    const Point3 u = sub(b, a), v = sub(c, a), w = sub(d, a);
    const double vol = dot(u, cross(v, w)) / 6;
    if (!(vol > 0)) return vol > 0 ? 0 : std::min(0.0, vol);
    const double s = m.quad(u) + m.quad(v) + m.quad(w) + m.quad(sub(c, b)) + m.quad(sub(d, b)) +
                     m.quad(sub(d, c));
    return 15552 * vol * vol * m.det() / (s * s * s);
  }
  double cached(int t) const { return Q_[t]; }
  bool positive(const std::array<int, 4>& t) const {
    return orient3d(P_[t[0]], P_[t[1]], P_[t[2]], P_[t[3]]) > 0;
  }
  bool is_bface(int a, int b, int c) const { return bface_.count(FaceKey(a, b, c)) > 0; }

  std::vector<int> shell(int a, int b) const {
    std::vector<int> s;
    for (const int t : VT_[a])
      if (std::find(T_[t].begin(), T_[t].end(), b) != T_[t].end()) s.push_back(t);
    return s;
  }
  /// Boundary faces around v (as vertex triples).
  std::vector<std::array<int, 3>> boundary_faces(int v) const {
    std::vector<std::array<int, 3>> out;
    std::unordered_set<std::uint64_t> seen;
    for (const int t : VT_[v])
      for (int i = 0; i < 4; ++i) {
        if (T_[t][i] == v) continue;
        std::array<int, 3> f{};
        int k = 0;
        for (int j = 0; j < 4; ++j)
          if (j != i) f[k++] = T_[t][j];
        if (!is_bface(f[0], f[1], f[2])) continue;
        FaceKey key(f[0], f[1], f[2]);
        const std::uint64_t h = FaceHash()(key);
        if (!seen.insert(h).second) continue;
        out.push_back(key.v);
      }
    return out;
  }
  bool is_boundary_edge(int a, int b) const {
    for (const int t : VT_[a]) {
      const auto& T = T_[t];
      if (std::find(T.begin(), T.end(), b) == T.end()) continue;
      for (const int c : T)
        if (c != a && c != b && is_bface(a, b, c)) return true;
    }
    return false;
  }
  Point3 normal(const std::array<int, 3>& f) const {
    return unit(cross(sub(P_[f[1]], P_[f[0]]), sub(P_[f[2]], P_[f[0]])));
  }

  /// Corners, ridges and flat surface vertices from the boundary faces.
  void classify() {
    kind_.assign(P_.size(), Interior);
    std::unordered_map<std::uint64_t, std::vector<std::pair<FaceKey, int>>> edge_faces;
    for (const auto& [k, marker] : bface_) {
      for (int i = 0; i < 3; ++i) {
        edge_faces[edge_key(k.v[i], k.v[(i + 1) % 3])].push_back({k, marker});
        kind_[k.v[i]] = Surface;
      }
    }
    const double c = std::cos(o_.ridge_angle * M_PI / 180);
    std::vector<int> ridge_degree(P_.size(), 0);
    for (const auto& [e, faces] : edge_faces) {
      bool ridge = faces.size() != 2;
      if (!ridge) {
        ridge = faces[0].second != faces[1].second;
        // Unsigned normals: the triangle orientation of the input is free.
        const double d = std::abs(dot(normal(faces[0].first.v), normal(faces[1].first.v)));
        ridge = ridge || d < c;
      }
      if (!ridge) continue;
      ridge_.insert(e);
      ++ridge_degree[e >> 32];
      ++ridge_degree[e & 0xffffffffu];
    }
    for (std::size_t v = 0; v < P_.size(); ++v) {
      if (ridge_degree[v] == 0) continue;
      kind_[v] = ridge_degree[v] == 2 ? Ridge : Corner;
    }
    // A ridge vertex where its ridge turns is a corner.
    for (std::size_t v = 0; v < P_.size(); ++v)
      if (kind_[v] == Ridge && !straight_ridge(static_cast<int>(v))) kind_[v] = Corner;
  }
  std::vector<int> ridge_neighbours(int v) const {
    std::vector<int> out;
    for (const int t : VT_[v])
      for (const int w : T_[t])
        if (w != v && ridge_.count(edge_key(v, w)) &&
            std::find(out.begin(), out.end(), w) == out.end())
          out.push_back(w);
    return out;
  }
  bool straight_ridge(int v) const {
    const auto n = ridge_neighbours(v);
    if (n.size() != 2) return false;
    const Point3 a = unit(sub(P_[n[0]], P_[v])), b = unit(sub(P_[n[1]], P_[v]));
    return dot(a, b) < -std::cos(o_.flat_angle * M_PI / 180);
  }
  /// v's boundary faces lie in one plane with one marker: (true, normal).
  bool flat(int v, Point3& n) const {
    const auto faces = boundary_faces(v);
    if (faces.empty()) return false;
    n = normal(faces[0]);
    const int marker = bface_.at(FaceKey(faces[0][0], faces[0][1], faces[0][2]));
    const double c = std::cos(o_.flat_angle * M_PI / 180);
    for (const auto& f : faces) {
      if (bface_.at(FaceKey(f[0], f[1], f[2])) != marker) return false;
      if (std::abs(dot(normal(f), n)) < c) return false;
    }
    return true;
  }

  void add_tet(const std::array<int, 4>& t, int region) {
    T_.push_back(t);
    Q_.push_back(quality(t));
    region_.push_back(region);
    dead_.push_back(0);
    const int id = static_cast<int>(T_.size()) - 1;
    for (const int v : t) VT_[v].push_back(id);
  }
  void kill_tet(int t) {
    dead_[t] = 1;
    for (const int v : T_[t]) {
      auto& l = VT_[v];
      l.erase(std::find(l.begin(), l.end(), t));
    }
  }
  void set_tet(int t, const std::array<int, 4>& nt) {
    for (const int v : T_[t]) {
      auto& l = VT_[v];
      l.erase(std::find(l.begin(), l.end(), t));
    }
    T_[t] = nt;
    Q_[t] = quality(nt);
    for (const int v : nt) VT_[v].push_back(t);
  }

  // --- split ---------------------------------------------------------------
  bool split(int a, int b) {
    const auto sh = shell(a, b);
    if (sh.empty()) return false;
    if (static_cast<long long>(P_.size()) >= o_.max_vertices) return false;
    // The metric midpoint: with the length density varying geometrically
    // from l_a to l_b (ratio r), half the metric length lies at
    // t = ln((1 + r)/2) / ln r. In a steep metric the Euclidean midpoint
    // leaves one half short, and the collapses undo the split.
    const Point3 e = sub(P_[b], P_[a]);
    const double la = std::sqrt(M_[a].quad(e)), lb = std::sqrt(M_[b].quad(e));
    const double r = lb / la;
    double t = 0.5;
    if (std::isfinite(r) && r > 0 && std::abs(r - 1) > 1e-3)
      t = std::clamp(std::log(0.5 * (1 + r)) / std::log(r), 0.2, 0.8);
    const Point3 mid{P_[a][0] + t * e[0], P_[a][1] + t * e[1], P_[a][2] + t * e[2]};
    const int m = static_cast<int>(P_.size());
    P_.push_back(mid);
    // Exact check of both halves before anything changes.
    for (const int t : sh) {
      auto t1 = T_[t], t2 = T_[t];
      for (auto& v : t1)
        if (v == b) v = m;
      for (auto& v : t2)
        if (v == a) v = m;
      if (!positive(t1) || !positive(t2)) {
        P_.pop_back();
        return false;
      }
    }
    M_.push_back(eval(mid));
    VT_.emplace_back();
    const bool ridge = ridge_.count(edge_key(a, b)) > 0;
    const bool boundary = is_boundary_edge(a, b);
    kind_.push_back(ridge ? Ridge : boundary ? Surface : Interior);
    // Boundary faces of the edge.
    if (boundary)
      for (const int t : sh)
        for (const int c : T_[t]) {
          if (c == a || c == b) continue;
          const auto it = bface_.find(FaceKey(a, b, c));
          if (it == bface_.end()) continue;
          const int marker = it->second;
          bface_.erase(it);
          bface_[FaceKey(a, m, c)] = marker;
          bface_[FaceKey(m, b, c)] = marker;
        }
    if (ridge) {
      ridge_.erase(edge_key(a, b));
      ridge_.insert(edge_key(a, m));
      ridge_.insert(edge_key(m, b));
    }
    for (const int t : sh) {
      auto t1 = T_[t], t2 = T_[t];
      for (auto& v : t1)
        if (v == b) v = m;
      for (auto& v : t2)
        if (v == a) v = m;
      set_tet(t, t1);
      add_tet(t2, region_[t]);
    }
    return true;
  }

  /// Every edge once, (a, b) with a < b, by vertex: the neighbours of a
  /// above it, marked (no sort of the 7 keys of every tetrahedron).
  std::vector<std::array<int, 2>> edges() const {
    std::vector<std::array<int, 2>> out;
    out.reserve(7 * P_.size());
    std::vector<int> mark(P_.size(), -1);
    for (int a = 0; a < static_cast<int>(P_.size()); ++a)
      for (const int t : VT_[a])
        for (const int b : T_[t])
          if (b > a && mark[b] != a) {
            mark[b] = a;
            out.push_back({a, b});
          }
    return out;
  }

  int split_pass() {
    std::vector<std::pair<double, std::array<int, 2>>> todo;
    for (const auto& e : edges()) {
      const double l = length(e[0], e[1]);
      if (l > kLong) todo.push_back({-l, e});
    }
    std::sort(todo.begin(), todo.end());
    // Every long edge of the pass's start, longest first: the halves are
    // not in the list.
    int n = 0;
    for (const auto& [neg, e] : todo) n += split(e[0], e[1]);
    return n;
  }

  // --- collapse ------------------------------------------------------------
  bool may_move_onto(int v, int w) const {
    switch (kind_[v]) {
      case Interior:
        return true;
      case Surface: {
        if (!is_boundary_edge(v, w)) return false;
        Point3 n;
        return flat(v, n);
      }
      case Ridge:
        return ridge_.count(edge_key(v, w)) > 0 && straight_ridge(v);
      default:
        return false;
    }
  }

  bool collapse(int v, int w, double longest = kCollapseLongest) {
    if (!may_move_onto(v, w)) return false;
    const auto sh = shell(v, w);
    if (sh.empty()) return false;
    double old_min = 1;
    for (const int t : VT_[v]) old_min = std::min(old_min, cached(t));
    double new_min = 1;
    std::vector<std::pair<int, std::array<int, 4>>> changed;
    for (const int t : VT_[v]) {
      if (std::find(sh.begin(), sh.end(), t) != sh.end()) continue;
      auto nt = T_[t];
      for (auto& x : nt)
        if (x == v) x = w;
      if (!positive(nt)) return false;
      new_min = std::min(new_min, quality(nt));
      changed.push_back({t, nt});
    }
    if (new_min < std::min(kCollapseFloor, 0.512 * old_min)) return false;  // q: 0.25, 0.8×
    // No edge much longer than √2 appears. Up to 1.5 is let through, to be
    // split next pass: in an anisotropic field nearly every collapse of a
    // short edge makes a neighbour a little over √2, and refusing those
    // leaves the short edges, and too many vertices, in place.
    for (const auto& [t, nt] : changed)
      for (const int x : nt)
        if (x != w && length(w, x) > longest) return false;
    // Boundary faces: those on the edge go, the others of v become w's, and
    // each must stay in its plane (the geometry is the input surface).
    if (kind_[v] != Interior) {
      const double c = std::cos(o_.flat_angle * M_PI / 180);
      std::vector<FaceKey> gone;
      std::vector<std::pair<FaceKey, int>> renamed;
      for (const auto& f : boundary_faces(v)) {
        const FaceKey key(f[0], f[1], f[2]);
        gone.push_back(key);
        if (std::find(f.begin(), f.end(), w) != f.end()) continue;
        auto g = f;
        for (auto& x : g)
          if (x == v) x = w;
        if (dot(normal(f), normal(g)) < c) return false;
        renamed.push_back({FaceKey(g[0], g[1], g[2]), bface_.at(key)});
      }
      for (const auto& k : gone) bface_.erase(k);
      for (const auto& [k, marker] : renamed) bface_[k] = marker;
      if (kind_[v] == Ridge) {
        for (const int x : ridge_neighbours(v)) {
          ridge_.erase(edge_key(v, x));
          if (x != w) ridge_.insert(edge_key(w, x));
        }
      }
    }
    for (const int t : sh) kill_tet(t);
    for (const auto& [t, nt] : changed) set_tet(t, nt);
    kind_[v] = Corner;  // dead: never moved or collapsed again
    return true;
  }

  int collapse_pass() {
    std::vector<std::pair<double, std::array<int, 2>>> todo;
    for (const auto& e : edges()) {
      const double l = length(e[0], e[1]);
      if (l < kShort) todo.push_back({l, e});
    }
    std::sort(todo.begin(), todo.end());
    std::vector<char> gone(P_.size(), 0);
    int n = 0;
    for (const auto& [l, e] : todo) {
      if (gone[e[0]] || gone[e[1]]) continue;
      if (VT_[e[0]].empty() || VT_[e[1]].empty()) continue;
      if (length(e[0], e[1]) >= kShort) continue;
      if (collapse(e[0], e[1])) {
        gone[e[0]] = 1;
        ++n;
      } else if (collapse(e[1], e[0])) {
        gone[e[1]] = 1;
        ++n;
      }
    }
    return n;
  }

  // --- exact count ---------------------------------------------------------
  long alive() const {
    long n = 0;
    for (const auto& l : VT_) n += !l.empty();
    return n;
  }

  /// Splits the longest edges or collapses the shortest, a batch per round
  /// (at most the difference, each vertex touched once), until the count is
  /// `target` or a round changes nothing. Returns the vertices added.
  long adjust_count(int target) {
    const long start = alive();
    if (std::abs(start - target) > o_.exact_tolerance * target) return 0;
    long n = start;
    int relax = 0;  // the collapses' longest-edge bound, kCountLongest[relax]
    while (n != target) {
      std::vector<std::pair<double, std::array<int, 2>>> todo;
      for (const auto& e : edges()) todo.push_back({length(e[0], e[1]), e});
      std::vector<char> touched(P_.size(), 0);
      long done = 0;
      if (n < target) {
        std::sort(todo.begin(), todo.end(), [](const auto& x, const auto& y) {
          return x.first > y.first || (x.first == y.first && x.second < y.second);
        });
        for (const auto& [l, e] : todo) {
          if (n + done >= target) break;
          if (touched[e[0]] || touched[e[1]]) continue;
          if (split(e[0], e[1])) {
            touched[e[0]] = touched[e[1]] = 1;
            ++done;
          }
        }
        n += done;
      } else {
        std::sort(todo.begin(), todo.end());
        const double longest = kCountLongest[relax];
        for (const auto& [l, e] : todo) {
          // Collapsing an edge of length l makes edges up to l plus the
          // neighbours' (about 1): longer ones cannot meet the bound, and
          // trying each of them every round cost seconds on large meshes.
          if (n - done <= target || l > longest - 0.5) break;
          if (touched[e[0]] || touched[e[1]] || VT_[e[0]].empty() || VT_[e[1]].empty()) continue;
          if (collapse(e[0], e[1], longest) || collapse(e[1], e[0], longest)) {
            touched[e[0]] = touched[e[1]] = 1;
            ++done;
          }
        }
        // A round that removed under a quarter of what was left has found
        // most of what the bound allows: the next one relaxes it (each round
        // tries every short edge again).
        const bool thin = done * 4 < n - target;
        n -= done;
        if (thin && relax + 1 < static_cast<int>(std::size(kCountLongest))) {
          ++relax;
          continue;
        }
      }
      if (done == 0) break;
    }
    return n - start;
  }

  // --- swaps ---------------------------------------------------------------
  /// Removes the interior edge (a, b) when a re-triangulation of its shell
  /// polygon raises the shell's minimum quality.
  bool remove_edge(int a, int b) {
    const auto sh = shell(a, b);
    const int n = static_cast<int>(sh.size());
    if (n < 3 || n > 7) return false;
    if (is_boundary_edge(a, b)) return false;
    const int region = region_[sh[0]];
    double old_min = 1;
    // The ring around the edge, in order: c → d for each shell tetrahedron
    // (a, b, c, d) positively oriented.
    int from[7], to[7];
    for (int k = 0; k < n; ++k) {
      const int t = sh[k];
      if (region_[t] != region) return false;
      old_min = std::min(old_min, cached(t));
      int c = -1, d = -1;
      for (const int x : T_[t])
        if (x != a && x != b) (c < 0 ? c : d) = x;
      if (!positive({a, b, c, d})) std::swap(c, d);
      from[k] = c;
      to[k] = d;
    }
    std::vector<int> ring{from[0]};
    for (int k = 1; k < n; ++k) {
      const int* it = std::find(from, from + n, ring.back());
      if (it == from + n) return false;
      ring.push_back(to[it - from]);
    }
    {
      const int* it = std::find(from, from + n, ring.back());
      if (it == from + n || to[it - from] != ring[0]) return false;
    }
    // Max-min triangulation of the ring: tets (r_i, r_j, r_k, b) and
    // (r_j, r_i, r_k, a). A triangle that cannot beat the shell's minimum
    // is out without its exact test (most are).
    const double bar = old_min * kGain + 1e-9;
    auto weight = [&](int i, int j, int k) {
      const std::array<int, 4> tb{ring[i], ring[j], ring[k], b}, ta{ring[j], ring[i], ring[k], a};
      const double q = std::min(quality(tb), quality(ta));
      if (!(q > bar)) return -1.0;
      if (!positive(tb) || !positive(ta)) return -1.0;
      return q;
    };
    double best[7][7];
    int cut[7][7];
    for (int len = 1; len < n; ++len)
      for (int i = 0; i + len < n; ++i) {
        const int j = i + len;
        if (len == 1) {
          best[i][j] = 2;
          continue;
        }
        best[i][j] = -2;
        for (int k = i + 1; k < j; ++k) {
          const double q = std::min({best[i][k], best[k][j], weight(i, k, j)});
          if (q > best[i][j]) {
            best[i][j] = q;
            cut[i][j] = k;
          }
        }
      }
    if (!(best[0][n - 1] > old_min * kGain + 1e-9)) return false;
    std::vector<std::array<int, 3>> tris;
    std::vector<std::array<int, 2>> stack{{0, n - 1}};
    while (!stack.empty()) {
      const auto [i, j] = stack.back();
      stack.pop_back();
      if (j - i < 2) continue;
      const int k = cut[i][j];
      tris.push_back({i, k, j});
      stack.push_back({i, k});
      stack.push_back({k, j});
    }
    for (const int t : sh) kill_tet(t);
    for (const auto& tr : tris) {
      add_tet({ring[tr[0]], ring[tr[1]], ring[tr[2]], b}, region);
      add_tet({ring[tr[1]], ring[tr[0]], ring[tr[2]], a}, region);
    }
    return true;
  }

  /// 2-3: the interior face of t opposite `i` replaced by the edge joining
  /// the two opposite vertices, when that raises the minimum quality.
  bool swap_face(int t, int i) {
    const auto T = T_[t];
    std::array<int, 3> f{T[(i + 1) % 4], T[(i + 2) % 4], T[(i + 3) % 4]};
    if (is_bface(f[0], f[1], f[2])) return false;
    const int d = T[i];
    int u = -1, e = -1;
    for (const int s : VT_[f[0]]) {
      if (s == t) continue;
      const auto& S = T_[s];
      if (std::find(S.begin(), S.end(), f[1]) == S.end() ||
          std::find(S.begin(), S.end(), f[2]) == S.end())
        continue;
      u = s;
      for (const int x : S)
        if (x != f[0] && x != f[1] && x != f[2]) e = x;
    }
    if (u < 0 || region_[u] != region_[t]) return false;
    const double old_min = std::min(cached(t), cached(u));
    // The three tetrahedra (f_k, f_k+1, d, e) tile the two exactly when the
    // edge d–e crosses the face: all three orientations agree (exact).
    std::array<std::array<int, 4>, 3> nt;
    int sign = 0;
    for (int k = 0; k < 3; ++k) {
      nt[k] = {f[k], f[(k + 1) % 3], d, e};
      const int o = orient3d(P_[nt[k][0]], P_[nt[k][1]], P_[nt[k][2]], P_[nt[k][3]]);
      if (o == 0 || (sign != 0 && o != sign)) return false;
      sign = o;
    }
    double new_min = 1;
    for (auto& x : nt) {
      if (sign < 0) std::swap(x[0], x[1]);
      new_min = std::min(new_min, quality(x));
    }
    if (!(new_min > old_min * kGain + 1e-9)) return false;
    const int region = region_[t];
    kill_tet(t);
    kill_tet(u);
    for (const auto& x : nt) add_tet(x, region);
    return true;
  }

  int swap_pass() {
    int n = 0;
    const int count = static_cast<int>(T_.size());
    for (int t = 0; t < count; ++t) {
      if (dead_[t] || cached(t) > kSwapBelow) continue;
      bool done = false;
      for (int i = 0; i < 4 && !done; ++i)
        for (int j = i + 1; j < 4 && !done; ++j) done = remove_edge(T_[t][i], T_[t][j]);
      for (int i = 0; i < 4 && !done && !dead_[t]; ++i) done = swap_face(t, i);
      n += done;
    }
    return n;
  }

  // --- smoothing -----------------------------------------------------------
  int smooth_pass() {
    int n = 0;
    std::vector<double> fresh;
    std::vector<int> seen(P_.size(), -1);
    for (int v = 0; v < static_cast<int>(P_.size()); ++v) {
      if (VT_[v].empty() || kind_[v] >= Ridge) continue;
      double old_min = 1;
      for (const int t : VT_[v]) old_min = std::min(old_min, cached(t));
      // Balls whose worst tetrahedron is good already are left alone.
      if (old_min > kSmoothAbove) continue;
      Point3 normal_v{0, 0, 0};
      if (kind_[v] == Surface && !flat(v, normal_v)) continue;
      // The mean of the neighbours (on the surface: its surface neighbours).
      Point3 c{0, 0, 0};
      int k = 0;
      for (const int t : VT_[v])
        for (const int w : T_[t]) {
          if (w == v || seen[w] == v) continue;
          seen[w] = v;
          if (kind_[v] == Surface && !is_boundary_edge(v, w)) continue;
          for (int i = 0; i < 3; ++i) c[i] += P_[w][i];
          ++k;
        }
      if (k == 0) continue;
      for (int i = 0; i < 3; ++i) c[i] /= k;
      Point3 step = sub(c, P_[v]);
      if (kind_[v] == Surface) {
        const double s = dot(step, normal_v);
        for (int i = 0; i < 3; ++i) step[i] -= s * normal_v[i];
      }
      const Point3 old_p = P_[v];
      const Tensor3 old_m = M_[v];
      bool moved = false;
      fresh.resize(VT_[v].size());
      for (const double f : {1.0, 0.5, 0.25}) {
        P_[v] = {old_p[0] + f * step[0], old_p[1] + f * step[1], old_p[2] + f * step[2]};
        M_[v] = eval(P_[v]);
        double new_min = 1;
        bool ok = true;
        for (std::size_t i = 0; i < VT_[v].size() && ok; ++i) {
          const auto& T = T_[VT_[v][i]];
          fresh[i] = quality(T);
          // A cheap reject first; the exact test only for what may be kept.
          ok = fresh[i] > old_min && positive(T);
          new_min = std::min(new_min, fresh[i]);
        }
        if (ok && new_min > old_min) {
          moved = true;
          for (std::size_t i = 0; i < VT_[v].size(); ++i) Q_[VT_[v][i]] = fresh[i];
          break;
        }
      }
      if (!moved) {
        P_[v] = old_p;
        M_[v] = old_m;
      }
      n += moved;
    }
    return n;
  }

  const MetricFunction3& metric_;
  const Remesh3Options& o_;
  std::vector<Point3> P_;
  std::vector<Tensor3> M_;
  std::vector<char> kind_;
  std::vector<std::array<int, 4>> T_;
  std::vector<double> Q_;  ///< cubed quality of each tetrahedron
  std::vector<int> region_;
  std::vector<char> dead_;
  std::vector<std::vector<int>> VT_;
  std::unordered_map<FaceKey, int, FaceHash> bface_;
  std::unordered_set<std::uint64_t> ridge_;
};

}  // namespace

MetricQuality3 measure_metric_quality3(const VolumeMesh& m, const MetricFunction3& metric) {
  MetricQuality3 q;
  q.vertices = m.n_vertices();
  q.tetrahedra = m.n_tetrahedra();
  std::vector<Tensor3> M;
  M.reserve(m.points.size());
  for (const auto& p : m.points) M.push_back(metric(p));
  std::vector<std::uint64_t> keys;
  for (const auto& t : m.tetrahedra)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) keys.push_back(edge_key(t[i], t[j]));
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  q.edges = static_cast<int>(keys.size());
  q.length_min = keys.empty() ? 0 : 1e300;
  long long unit = 0;
  double sum = 0;
  for (const auto k : keys) {
    const int a = static_cast<int>(k >> 32), b = static_cast<int>(k & 0xffffffffu);
    const double l = edge_length(m.points[a], m.points[b], M[a], M[b]);
    unit += l >= kShort && l <= kLong;
    sum += l;
    q.length_min = std::min(q.length_min, l);
    q.length_max = std::max(q.length_max, l);
  }
  if (!keys.empty()) {
    q.unit_edge_fraction = static_cast<double>(unit) / keys.size();
    q.length_mean = sum / keys.size();
  }
  q.quality_min = m.tetrahedra.empty() ? 0 : 1;
  double qs = 0;
  for (const auto& t : m.tetrahedra) {
    const double x = metric_quality(m.points[t[0]], m.points[t[1]], m.points[t[2]], m.points[t[3]],
                                    M[t[0]], M[t[1]], M[t[2]], M[t[3]]);
    q.quality_min = std::min(q.quality_min, x);
    q.quality_below_0_1 += x < 0.1;
    qs += x;
  }
  if (!m.tetrahedra.empty()) {
    q.quality_mean = qs / m.n_tetrahedra();
    q.below_10_degrees_share =
        static_cast<double>(tet_quality(m).below_10_degrees) / m.n_tetrahedra();
    q.complexity = complexity(m, Metric3{M});
    q.expected_vertices = expected_vertices3(q.complexity);
  }
  return q;
}

VolumeMesh remesh3(const VolumeMesh& mesh, const MetricFunction3& metric,
                   const Remesh3Options& options, Remesh3Report* report) {
  const auto start = std::chrono::steady_clock::now();
  mesh.validate("remesh3 input");
  COADAPT_CHECK(!mesh.tetrahedra.empty(), "remesh3: the input has no tetrahedra");
  Remesher3 r(mesh, metric, options);
  Remesh3Report local;
  r.run(local);
  VolumeMesh out = r.output();
  const MeshCheck check = out.check();
  COADAPT_VERIFY(check.ok, "remesh3 left an invalid mesh: ", check.message);
  local.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  local.quality = measure_metric_quality3(out, metric);
  if (report) *report = local;
  return out;
}

}  // namespace coadapt
