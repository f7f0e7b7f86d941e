// Unit mesh of a metric by local operations (split, collapse, flip, smooth),
// in bounded passes, followed by the ACVT optimisation.
#include "coadapt/mesh/remesh.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/resources.hpp"
#include "work_mesh.hpp"

namespace coadapt {

namespace {

using detail::kNone;
using detail::WorkMesh;
using Clock = std::chrono::steady_clock;

constexpr double kLongEdge = 1.4142135623730951;   // √2
constexpr double kShortEdge = 0.7071067811865476;  // 1/√2

struct EdgeRef {
  double length;
  int a, b;
  int t, i;  ///< where the edge was when collected (checked before use)
};

/// Calls f(t, i, a, b, boundary) once for every edge of the live triangles:
/// edge i of triangle t, from a to b, boundary when it has no neighbour.
template <typename F>
void for_each_edge(const WorkMesh& w, F f) {
  for (int t = 0; t < w.n_triangle_slots(); ++t) {
    if (!w.alive(t)) continue;
    for (int i = 0; i < 3; ++i) {
      const int n = w.nb[t][i];
      if (n >= 0 && n / 3 < t) continue;
      f(t, i, w.v[t][(i + 1) % 3], w.v[t][(i + 2) % 3], n < 0);
    }
  }
}

/// Unique edges (a < b by slot order of the triangle) whose length satisfies
/// `keep`; with since > 0, only edges with an endpoint touched at or after
/// that epoch (the others are as the previous pass left them).
template <typename Keep>
std::vector<EdgeRef> collect_edges(const WorkMesh& w, Keep keep, int since = 0) {
  std::vector<EdgeRef> out;
  for_each_edge(w, [&](int t, int i, int a, int b, bool) {
    if (since > 0 && !w.touched_since(a, since) && !w.touched_since(b, since)) return;
    const double l = w.length(a, b);
    if (keep(l)) out.push_back({l, std::min(a, b), std::max(a, b), t, i});
  });
  return out;
}

/// Orders `edges` by length classes of ratio 2^(1/8), the longest class first
/// when `longest_first` (splits), else the shortest (collapses), and in
/// collection order (mesh order) within a class: a stable counting sort. A
/// global length order would visit the mesh at random (a cache miss per edge
/// at 10⁶ vertices); within a class of 9 % the order hardly matters to the
/// result, and the processing stays deterministic.
void order_by_length_class(std::vector<EdgeRef>& edges, bool longest_first) {
  constexpr int kLow = -256, kHigh = 255;  // classes beyond are clamped
  std::vector<int> cls(edges.size());
  std::vector<int> start(kHigh - kLow + 2, 0);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const double c = std::floor(8 * std::log2(edges[e].length));
    const int k = c < kLow ? kLow : c > kHigh ? kHigh : static_cast<int>(c);
    cls[e] = longest_first ? kHigh - k : k - kLow;
    ++start[cls[e] + 1];
  }
  for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
  std::vector<EdgeRef> sorted(edges.size());
  for (std::size_t e = 0; e < edges.size(); ++e) sorted[start[cls[e]]++] = edges[e];
  edges.swap(sorted);
}

/// ∫√det M over the live triangles (vertex tensors averaged per triangle).
double work_complexity(const WorkMesh& w) {
  double c = 0;
  for (std::size_t t = 0; t < w.v.size(); ++t) {
    if (w.tdead[t]) continue;
    const auto& tri = w.v[t];
    double s = 0;
    for (const int a : tri) s += std::sqrt(std::max(0.0, w.m[a].det()));
    c += signed_area(w.p[tri[0]], w.p[tri[1]], w.p[tri[2]]) * s / 3;
  }
  return c;
}

/// Edge-length counts of a working mesh, each edge once, its lengths times
/// `scale`: the unit range [1/√2, √2] and "far" (a factor 2 outside it).
struct EdgeStats {
  long n = 0, unit = 0, far = 0;
  double min = INFINITY, max = 0;
};

EdgeStats edge_stats(const WorkMesh& w, double scale) {
  EdgeStats s;
  for_each_edge(w, [&](int, int, int a, int b, bool) {
    const double l = scale * w.length(a, b);
    ++s.n;
    s.unit += l >= kShortEdge && l <= kLongEdge;
    s.far += l < 0.5 * kShortEdge || l > 2 * kLongEdge;
    s.min = std::min(s.min, l);
    s.max = std::max(s.max, l);
  });
  return s;
}

/// Expected vertex count of a unit mesh of the working mesh's metric
/// divided by `scale` (the density correction the remesher applies),
/// boundary included: 2C/√3 + L_∂/2 (`expected_vertices_with_boundary`).
double work_expected_vertices(const WorkMesh& w, double scale) {
  double boundary = 0;
  for_each_edge(w, [&](int, int, int a, int b, bool on_boundary) {
    if (on_boundary) boundary += w.length(a, b);
  });
  return expected_vertices(work_complexity(w)) / scale + 0.5 * boundary / std::sqrt(scale);
}

/// More vertices than this factor times 2C/√3 (plus 2000): no unit mesh exists.
constexpr double kUnrealisableFactor = 8;
// From 10⁴ vertices on, the passes stop when fewer than 1/kCleanupShare of
// the vertices changed: the last passes each cost a sizeable share of a
// growth pass, and the clean-up after the ACVT treats the same edges anyway
// (docs/design.md, "The remesher's constants", has the measurements).
constexpr long kCleanupShare = 25;
// At any size the passes stop when fewer than 1/kTailShare of the vertices
// changed: the last passes' splits and collapses undo each other.
constexpr long kTailShare = 500;
// A pass splitting more than 1/kGrowthShare of the vertices is followed by
// one smoothing sweep instead of RemeshOptions::smoothing_sweeps: most of
// what it smooths is split again by the next pass (and the ACVT ends it all).
constexpr long kGrowthShare = 10;

long split_pass(WorkMesh& w, double max_vertices = 1e300, int since = 0) {
  auto edges = collect_edges(
      w, [](double l) { return l > kLongEdge; }, since);
  order_by_length_class(edges, true);
  long n = 0;
  for (const auto& e : edges) {
    int t = e.t, i = e.i;
    const int x = w.v[t][(i + 1) % 3], y = w.v[t][(i + 2) % 3];
    const bool same = w.alive(t) && std::min(x, y) == e.a && std::max(x, y) == e.b;
    if (!same && !w.find_edge(e.a, e.b, t, i)) continue;
    // Neighbouring splits can have made this edge's split a bad idea: the
    // two new edges to the opposite vertices must not be very short.
    n += w.split(t, i);
    if (w.n_live_vertices() > max_vertices) break;
  }
  return n;
}

/// Collapses edges shorter than `below` (the unit range's 1/√2 unless
/// coarsening a mesh that is too dense), shortest class first; with
/// `max_collapses` ≥ 0, at most that many, evenly in mesh order; none that
/// makes an edge longer than `max_length`.
long collapse_pass(WorkMesh& w, int since = 0, double below = kShortEdge, long max_collapses = -1,
                   double max_length = kLongEdge) {
  auto edges = collect_edges(
      w, [below](double l) { return l < below; }, since);
  long n = 0;
  // With a budget, the candidates are taken evenly in mesh order (error
  // diffusion, deterministic): the coarsening spreads over the domain
  // instead of exhausting the budget where the mesh order begins.
  const double rate =
      max_collapses >= 0 && !edges.empty() ? static_cast<double>(max_collapses) / edges.size() : 1;
  if (max_collapses < 0) order_by_length_class(edges, false);
  double credit = 0;
  for (const auto& e : edges) {
    if (max_collapses >= 0) {
      if (n >= max_collapses) break;
      credit += rate;
      if (credit < 1) continue;
      credit -= 1;
    }
    if (w.vdead[e.a] || w.vdead[e.b]) continue;
    if (w.length(e.a, e.b) >= below) continue;
    // Remove the vertex of the lower kind (interior before boundary).
    const bool a_first = static_cast<int>(w.kind[e.a]) <= static_cast<int>(w.kind[e.b]);
    const int x = a_first ? e.a : e.b, y = a_first ? e.b : e.a;
    if (w.collapse(x, y, max_length, 0.3) || w.collapse(y, x, max_length, 0.3)) ++n;
  }
  return n;
}

/// Smoothing sweeps; with `only_below` < 1, only the vertices of triangles
/// whose quality is below it; with since > 0, only the vertices touched at or
/// after that epoch (the region grows by the moves of each sweep). After the
/// first sweep, only the vertices whose ball changed since their last visit:
/// a vertex's target and its ball's qualities depend on nothing else, so
/// the others would do what they did (the same meshes, fewer visits).
long smooth_pass(WorkMesh& w, int sweeps, double only_below = 2.0, int since = 0) {
  long moved = 0;
  std::vector<int> ball;
  std::vector<double> new_q;
  std::vector<char> changed(sweeps > 1 ? w.n_vertex_slots() : 0, 0);
  // Triangle qualities, computed when first needed and kept current by the
  // moves (the only operation of this pass).
  std::vector<double> tq(w.n_triangle_slots(), -1);
  auto quality = [&](int t) {
    if (tq[t] < 0) tq[t] = w.quality(t);
    return tq[t];
  };
  const double s3 = std::sqrt(3.0) / 2;
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    for (int a = 0; a < w.n_vertex_slots(); ++a) {
      if (w.vdead[a] || w.kind[a] == VertexKind::Corner) continue;
      if (sweep == 0 ? since > 0 && !w.touched_since(a, since) : !changed[a]) continue;
      if (sweeps > 1) changed[a] = 0;
      w.ball(a, ball);
      double old_min = INFINITY;
      for (const int t : ball) old_min = std::min(old_min, quality(t));
      if (old_min >= only_below) continue;
      Point2 target{0, 0};
      int e1 = -1, e2 = -1;  // a boundary vertex's segment neighbours
      double f = 0;          // and its move along the chord e1 → e2
      if (w.kind[a] == VertexKind::Interior) {
        // Mean of the points that make each ball triangle (a, p1, p2)
        // equilateral in M = M(a): with S = M^{1/2} and J the rotation by
        // 90°, x = (p1 + p2)/2 + (√3/2) S⁻¹JS (p2 − p1), and S⁻¹JS = JM/√det M.
        const Tensor2& M = w.m[a];
        const double g = s3 / std::sqrt(M.det());
        double sx = 0, sy = 0;
        for (const int t : ball) {
          const int i = w.local(t, a);
          const auto& p1 = w.p[w.v[t][(i + 1) % 3]];
          const auto& p2 = w.p[w.v[t][(i + 2) % 3]];
          const double dx = p2[0] - p1[0], dy = p2[1] - p1[1];
          const double mx = M.m11 * dx + M.m12 * dy, my = M.m12 * dx + M.m22 * dy;
          sx += 0.5 * (p1[0] + p2[0]) - g * my;
          sy += 0.5 * (p1[1] + p2[1]) + g * mx;
        }
        target = {sx / ball.size(), sy / ball.size()};
      } else {
        // Along the boundary curve, to where both boundary edges have equal
        // metric length.
        if (!w.segment_neighbours(a, e1, e2)) continue;
        const double l1 = w.length(e1, a), l2 = w.length(a, e2);
        f = 0.5 * (l2 - l1) / (l1 + l2);
      }
      const Point2 from = w.p[a];
      // The point a fraction omega of the way to the target (on the curve
      // for a boundary vertex).
      const auto toward = [&](double omega) -> Point2 {
        if (e1 < 0)
          return {from[0] + omega * (target[0] - from[0]), from[1] + omega * (target[1] - from[1])};
        const double g = omega * f, ex = w.p[e2][0] - w.p[e1][0], ey = w.p[e2][1] - w.p[e1][1];
        return w.on_reference(
            detail::curve_point(w.p[e1], from, w.p[e2], {from[0] + g * ex, from[1] + g * ey}),
            w.vmark[a], 0.5 * std::hypot(ex, ey));
      };
      if (e1 >= 0) target = toward(1);
      // A move of under 1 % of a unit edge changes nothing that matters.
      if (w.m[a].quad(target[0] - from[0], target[1] - from[1]) < 1e-4) continue;
      for (const double omega : {1.0, 0.5}) {
        const Point2 x = toward(omega);
        if (w.move(a, x, ball, old_min, &new_q)) {
          for (std::size_t k = 0; k < ball.size(); ++k) tq[ball[k]] = new_q[k];
          if (sweeps > 1)
            for (const int t : ball)
              for (const int y : w.v[t]) changed[y] = 1;
          ++moved;
          break;
        }
      }
    }
  }
  return moved;
}

}  // namespace

namespace {

/// Huang's alignment and equidistribution measures (MetricMeshQuality).
void huang_measures(const Mesh& mesh, const Metric& metric, MetricMeshQuality& q) {
  const std::size_t n = mesh.triangles.size();
  if (n == 0) return;
  std::vector<double> density(n);  // det F_K √det M̄_K
  double a2 = 0, mean = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const auto& t = mesh.triangles[k];
    const Point2 &p0 = mesh.points[t[0]], &p1 = mesh.points[t[1]], &p2 = mesh.points[t[2]];
    const Tensor2& m0 = metric.tensors[t[0]];
    const Tensor2& m1 = metric.tensors[t[1]];
    const Tensor2& m2 = metric.tensors[t[2]];
    const Tensor2 M{(m0.m11 + m1.m11 + m2.m11) / 3, (m0.m12 + m1.m12 + m2.m12) / 3,
                    (m0.m22 + m1.m22 + m2.m22) / 3};
    // F = E R⁻¹, E = [p1 − p0, p2 − p0], R = [1, 1/2; 0, √3/2] (the unit
    // equilateral triangle's edges).
    const double e11 = p1[0] - p0[0], e21 = p1[1] - p0[1], e12 = p2[0] - p0[0], e22 = p2[1] - p0[1];
    const double s = 2 / std::sqrt(3.0);
    const double f11 = e11, f21 = e21, f12 = (e12 - 0.5 * e11) * s, f22 = (e22 - 0.5 * e21) * s;
    const double det_f = f11 * f22 - f12 * f21;
    const double sqrt_det_m = std::sqrt(std::max(0.0, M.m11 * M.m22 - M.m12 * M.m12));
    // tr(FᵀMF): the sum over F's columns c of cᵀMc.
    const double trace = M.m11 * (f11 * f11 + f12 * f12) + 2 * M.m12 * (f11 * f21 + f12 * f22) +
                         M.m22 * (f21 * f21 + f22 * f22);
    const double ali = det_f > 0 && sqrt_det_m > 0 ? trace / (2 * det_f * sqrt_det_m) : INFINITY;
    q.alignment_max = std::max(q.alignment_max, ali);
    a2 += ali * ali;
    density[k] = std::abs(det_f) * sqrt_det_m;
    mean += density[k];
  }
  q.alignment_l2 = std::sqrt(a2 / n);
  mean /= n;
  double e2 = 0;
  for (const double d : density) {
    const double eq = mean > 0 ? d / mean : 0;
    q.equidistribution_max = std::max(q.equidistribution_max, eq);
    e2 += eq * eq;
  }
  q.equidistribution_l2 = std::sqrt(e2 / n);
}

}  // namespace

MetricMeshQuality measure(const Mesh& mesh, const Metric& metric) {
  COADAPT_CHECK(metric.n_vertices() == mesh.n_vertices(), "metric has ", metric.n_vertices(),
                " tensors for ", mesh.n_vertices(), " vertices");
  MetricMeshQuality q;
  q.n_vertices = mesh.n_vertices();
  q.n_triangles = mesh.n_triangles();
  q.complexity = complexity(mesh, metric);
  q.expected_vertices = expected_vertices(q.complexity);
  const auto edges = unique_edges(mesh);
  q.edge_length_min = INFINITY;
  double sum = 0;
  long unit = 0;
  for (const auto& e : edges) {
    const double l = edge_length(mesh.points[e[0]], mesh.points[e[1]], metric.tensors[e[0]],
                                 metric.tensors[e[1]]);
    q.edge_length_min = std::min(q.edge_length_min, l);
    q.edge_length_max = std::max(q.edge_length_max, l);
    sum += l;
    unit += (l >= kShortEdge && l <= kLongEdge);
    q.edges_far += (l < 0.5 * kShortEdge || l > 2 * kLongEdge);
  }
  q.n_edges = static_cast<int>(edges.size());
  q.edge_length_mean = edges.empty() ? 0 : sum / edges.size();
  q.unit_edge_fraction = edges.empty() ? 0 : static_cast<double>(unit) / edges.size();
  q.quality_min = INFINITY;
  double qs = 0;
  for (const auto& t : mesh.triangles) {
    if (orient2d(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]]) <= 0) ++q.inverted;
    const double qt =
        metric_quality(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]],
                       metric.tensors[t[0]], metric.tensors[t[1]], metric.tensors[t[2]]);
    q.quality_min = std::min(q.quality_min, qt);
    q.quality_below_0_3 += qt < 0.3;
    qs += qt;
  }
  q.quality_mean = mesh.triangles.empty() ? 0 : qs / mesh.triangles.size();
  huang_measures(mesh, metric, q);
  return q;
}

std::vector<double> metric_qualities(const Mesh& mesh, const Metric& metric) {
  std::vector<double> q(mesh.triangles.size());
  for (std::size_t k = 0; k < q.size(); ++k) {
    const auto& t = mesh.triangles[k];
    q[k] = metric_quality(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]],
                          metric.tensors[t[0]], metric.tensors[t[1]], metric.tensors[t[2]]);
  }
  return q;
}

namespace {

/// The field times a constant.
class Scaled : public MetricField {
 public:
  Scaled(const MetricField& f, double a) : f_(f), a_(a) {}
  Tensor2 at(const Point2& p, int& hint) const override { return a_ * f_.at(p, hint); }

 private:
  const MetricField& f_;
  double a_;
};

/// Splits the longest edges (deficit) or collapses the shortest (excess)
/// of `w` until it has `target` vertices, each round taking edges whose
/// endpoints the round has not touched yet (the changes spread over the
/// mesh instead of piling up where the extreme edges are); later rounds
/// allow any edge.
/// Returns the signed change of the vertex count.
long adjust_count(WorkMesh& w, int target) {
  const int start = w.n_live_vertices();
  for (int round = 0; round < 6 && w.n_live_vertices() != target; ++round) {
    const bool add = w.n_live_vertices() < target;
    const int since = ++w.epoch;
    const bool spread = round < 3;
    auto edges = collect_edges(w, [](double) { return true; });
    // Longest (shortest) first; ties in mesh order: deterministic.
    std::stable_sort(edges.begin(), edges.end(), [add](const EdgeRef& x, const EdgeRef& y) {
      return add ? x.length > y.length : x.length < y.length;
    });
    for (const auto& e : edges) {
      if (w.n_live_vertices() == target) break;
      if (w.vdead[e.a] || w.vdead[e.b]) continue;
      if (spread && (w.touched_since(e.a, since) || w.touched_since(e.b, since))) continue;
      if (add) {
        int t = e.t, i = e.i;
        const int x = w.v[t][(i + 1) % 3], y = w.v[t][(i + 2) % 3];
        const bool same = w.alive(t) && std::min(x, y) == e.a && std::max(x, y) == e.b;
        if (!same && !w.find_edge(e.a, e.b, t, i)) continue;
        w.split(t, i);
      } else {
        int t, i;
        if (!w.find_edge(e.a, e.b, t, i)) continue;
        // Removing a vertex of a unit mesh leaves edges longer than √2:
        // allow 2 (the optimisation or the smoothing shortens them).
        const double max_length = 2.0;
        const bool a_first = static_cast<int>(w.kind[e.a]) <= static_cast<int>(w.kind[e.b]);
        const int x = a_first ? e.a : e.b, y = a_first ? e.b : e.a;
        if (!w.collapse(x, y, max_length, 0.3)) w.collapse(y, x, max_length, 0.3);
      }
    }
  }
  return w.n_live_vertices() - start;
}

/// `adjust_count`, then flips and smoothing of what it changed. Returns
/// the signed change of the vertex count.
long match_count(WorkMesh& w, int target, int sweeps) {
  const int first = w.epoch + 1;
  const long change = adjust_count(w, target);
  if (change == 0) return 0;
  w.flip_sweeps(8, first);
  smooth_pass(w, std::max(1, sweeps), 2.0, first);
  w.flip_sweeps(8, first);
  return change;
}

}  // namespace

Mesh remesh(const Mesh& input, const MetricField& user_field, const RemeshOptions& options,
            RemeshReport* report) {
  const auto start = Clock::now();
  COADAPT_CHECK(options.density_correction > 0.5 && options.density_correction <= 2,
                "remesh: density correction ", options.density_correction, " outside (0.5, 2]");
  const Scaled field(user_field, options.density_correction);
  input.validate("remesh input");
  COADAPT_CHECK(options.max_passes >= 0 && options.smoothing_sweeps >= 0,
                "remesh: negative pass counts");
  const double max_vertices =
      options.max_vertices > 0 ? options.max_vertices : vertex_budget(kRemeshBytesPerVertex);
  RemeshReport rep;
  bool unrealisable = false;
  const detail::BoundaryReference geometry(options.geometry ? *options.geometry : input);
  auto wp = std::make_unique<WorkMesh>(input, field);
  wp->reference = &geometry;
  detail::OpStats done;  // operations of the working meshes already replaced
  auto retire = [&done](const WorkMesh& w) {
    done.splits += w.stats.splits, done.collapses += w.stats.collapses;
    done.flips += w.stats.flips, done.moves += w.stats.moves;
  };
  int ordered_at = wp->n_live_vertices();
  double asked = 0;  // 2C/√3 on the working mesh
  // Epochs: pass k stamps what it changes with epoch k + 2 (the working
  // mesh starts at 1); a pass revisits only the edges with an endpoint the
  // previous pass touched, and smooths only what the pass itself touched.
  int previous = 0;  // 0: every edge
  // Splits append vertices and triangles at the end: renumber along the
  // Hilbert curve when the mesh has grown, for memory locality in the
  // flips and smoothing that follow.
  auto renumber_if_grown = [&]() {
    WorkMesh& w = *wp;
    if (w.n_live_vertices() <= 20000 || w.n_live_vertices() <= 1.25 * ordered_at) return false;
    Mesh tmp = w.to_mesh();
    detail::VertexMetric carried = w.live_metric();
    carried.renumber(reorder_for_locality(tmp));
    retire(w);
    wp = std::make_unique<WorkMesh>(tmp, field, &carried);
    wp->reference = &geometry;
    if (asked > wp->n_live_vertices() && asked < 0.5 * max_vertices)
      wp->reserve(static_cast<int>(1.1 * asked) + 1000);
    ordered_at = wp->n_live_vertices();
    return true;
  };
  for (int pass = 0; pass < options.max_passes; ++pass) {
    int current = ++wp->epoch;
    const long ns = split_pass(*wp, max_vertices, previous);
    COADAPT_CHECK(wp->n_live_vertices() <= max_vertices, "remesh: the metric asks for more than ",
                  static_cast<long long>(max_vertices), " vertices, more than memory holds (",
                  wp->n_live_vertices(), " after ", pass + 1,
                  " split passes); bound it (h min) or scale it down");
    // A metric whose anisotropy is too strong for how fast it turns has no
    // unit mesh: edges that cannot align are split on and on. Many more
    // vertices than its complexity asks for is the sign; stop there with
    // the valid mesh so far. (The complexity on the current mesh: computed
    // while the mesh grows, and whenever the count leaves the range it predicts.)
    if (pass < 4 || ns > wp->n_live_vertices() / 100 || wp->n_live_vertices() > 2 * asked)
      asked = expected_vertices(work_complexity(*wp));
    if (pass == 0 && asked < 0.5 * max_vertices) wp->reserve(static_cast<int>(1.1 * asked) + 1000);
    if (wp->n_live_vertices() > kUnrealisableFactor * asked + 2000) {
      rep.status = RemeshStatus::Degraded;
      rep.message = detail::concat(
          "the metric cannot be realised: ", wp->n_live_vertices(), " vertices after ", pass + 1,
          " passes for a complexity asking for ", static_cast<long long>(asked),
          " (anisotropy too strong for its variation?)");
      rep.passes = pass + 1;
      unrealisable = true;
      break;
    }
    const long nc = collapse_pass(*wp, previous);
    // A renumbered mesh starts at epoch 1 with every vertex touched.
    if (renumber_if_grown()) current = 1;
    WorkMesh& w = *wp;
    w.flip_sweeps(8, current);
    // While the mesh still grows by more than kGrowthShare per pass, one
    // smoothing sweep: the next pass's splits change most of it again.
    const int sweeps = ns > w.n_live_vertices() / kGrowthShare
                           ? std::min(1, options.smoothing_sweeps)
                           : options.smoothing_sweeps;
    // The flips have converged on what the splits and collapses changed:
    // after the smoothing, only around what it moved (a later epoch).
    const int smoothed = ++w.epoch;
    smooth_pass(w, sweeps, 2.0, current);
    w.flip_sweeps(8, smoothed);
    previous = current;
    rep.passes = pass + 1;
    if (options.progress)
      options.progress(detail::concat("remesh pass ", pass + 1, ": ", w.n_live_vertices(),
                                      " vertices, ", ns, " splits, ", nc, " collapses"));
    // Converged, or fewer than 0.2 % changes (kTailShare: a handful of
    // splits and collapses undoing each other); from 10⁴ vertices on, fewer
    // than 4 % (kCleanupShare). The clean-up after the ACVT optimisation
    // takes care of the rest.
    const long changes = ns + nc;
    if (changes == 0) break;
    if (changes <= w.n_live_vertices() / kTailShare) break;
    if (w.n_live_vertices() >= 10000 && changes <= w.n_live_vertices() / kCleanupShare) break;
  }
  // Too dense for its metric: every edge in the unit range, but short on
  // average. Midpoint splits of a symmetric start (a structured mesh in a
  // constant metric) stop at right triangles with legs ≈ 0.8, 41 % more
  // vertices than a unit mesh, a configuration the flips, the smoothing
  // and the ACVT all leave as it is. Collapse edges below unit length, as
  // many as the excess and evenly over the mesh, then pass as usual.
  // (Measured against the count of the field itself, without the density
  // correction: equilateral unit meshes have it; 5 % more starts it.)
  double expected_now = -1;  // the expected count of the current mesh (-1: not known)
  for (int round = 0, before = 0; round < 3 && !unrealisable; ++round) {
    WorkMesh& w = *wp;
    if (round > 0 && w.n_live_vertices() > 0.99 * before) break;  // no longer moving
    before = w.n_live_vertices();
    const double expected = work_expected_vertices(w, options.density_correction);
    expected_now = expected;
    // Below 400 vertices the boundary and the corners make the count less
    // predictable than 5 %.
    if (expected < 400 || w.n_live_vertices() <= (round == 0 ? 1.05 : 1.02) * expected) break;
    const long excess = static_cast<long>(w.n_live_vertices() - expected);
    // Removing a vertex of a mesh that dense leaves edges of up to twice
    // its edge length: allow 2, the ACVT shortens them before the splits.
    const long nc = collapse_pass(w, 0, 1.0, excess, 2.0);
    if (nc == 0) break;
    w.flip_sweeps(8);
    // The holes the collapses leave are spread out by a few ACVT
    // iterations (smoothing alone is too local: the splits would put the
    // structure back); then the usual split/collapse pass on every edge.
    Mesh tmp = w.to_mesh();
    detail::VertexMetric carried = w.live_metric();
    AcvtOptions relax = options.acvt;
    relax.iterations = 5;
    retire(w);
    detail::optimize_acvt_unchecked(tmp, field, relax, &carried, &geometry);
    wp = std::make_unique<WorkMesh>(tmp, field, &carried);
    wp->reference = &geometry;
    WorkMesh& r = *wp;
    const int current = ++r.epoch;
    const long ns = split_pass(r, max_vertices);
    const long nc2 = collapse_pass(r);
    r.flip_sweeps(8, current);
    const int smoothed = ++r.epoch;
    smooth_pass(r, options.smoothing_sweeps, 2.0, current);
    r.flip_sweeps(8, smoothed);
    rep.passes += 2;
    expected_now = -1;
    if (options.progress)
      options.progress(detail::concat("coarsening pass: ", r.n_live_vertices(), " vertices for ",
                                      static_cast<long>(expected), " expected, ", nc, " + ", nc2,
                                      " collapses, ", ns, " splits"));
  }
  // Still more than 5 % too dense: small meshes (from 30 expected vertices;
  // the rounds start at 400), or rounds whose splits put the structure back.
  // Collapse to the expected count directly (spread over the mesh), unless
  // a count was asked for (below).
  if (!unrealisable && options.exact_vertices == 0) {
    WorkMesh& w = *wp;
    const double expected =
        expected_now >= 0 ? expected_now : work_expected_vertices(w, options.density_correction);
    if (expected >= 30 && w.n_live_vertices() > 1.05 * expected)
      match_count(w, static_cast<int>(std::lround(expected)), options.smoothing_sweeps);
  }
  // The edge lengths in the user's metric: the working metric is the
  // field times the density correction, lengths scale by its square root.
  const double to_user = 1 / std::sqrt(options.density_correction);
  const bool optimise = options.acvt.iterations > 0 && !unrealisable;
  // Exactly the count asked, when the passes ended close to it.
  const auto match_exact = [&](WorkMesh& x) {
    const int n = x.n_live_vertices(), target = options.exact_vertices;
    if (target < 3 || unrealisable || std::abs(n - target) > options.exact_tolerance * target)
      return;
    rep.count_adjustment += match_count(x, target, options.smoothing_sweeps);
  };
  // Before the optimisation, which spreads the change over the mesh (the
  // halves of a split edge are short, the edges round a collapse long);
  // again after its clean-up, for the few vertices that changes.
  WorkMesh& w = *wp;
  match_exact(w);
  const auto quality_min = [](const WorkMesh& x) {
    double q = INFINITY;
    for (int t = 0; t < x.n_triangle_slots(); ++t)
      if (x.alive(t)) q = std::min(q, x.quality(t));
    return std::isfinite(q) ? q : 0.0;
  };
  EdgeStats lengths;
  if (!optimise) {
    lengths = edge_stats(w, to_user);
    rep.quality_min = quality_min(w);
  }
  retire(w);
  rep.splits = done.splits, rep.collapses = done.collapses, rep.flips = done.flips,
  rep.moves = done.moves;
  Mesh out = w.to_mesh();
  detail::VertexMetric carried = w.live_metric();
  wp.reset();
  carried.renumber(reorder_for_locality(out));
  const auto acvt_start = Clock::now();
  if (optimise) {
    if (options.progress) options.progress("ACVT optimisation");
    rep.acvt = detail::optimize_acvt_unchecked(out, field, options.acvt, &carried, &geometry);
  }
  if (optimise) {
    // Clean-up after the optimisation: the few edges it stretched or shrank
    // past the unit range, and the vertices of its worst triangles.
    // The optimisation ended with a reconnection: flips only around what
    // the clean-up changes (epochs).
    WorkMesh c(out, field, &carried);
    c.reference = &geometry;
    const int changed = ++c.epoch;
    split_pass(c);
    collapse_pass(c);
    c.flip_sweeps(8, changed);
    const int moved = ++c.epoch;
    smooth_pass(c, 3, 0.6);
    c.flip_sweeps(8, moved);
    match_exact(c);
    rep.splits += c.stats.splits;
    rep.collapses += c.stats.collapses;
    rep.flips += c.stats.flips;
    rep.moves += c.stats.moves;
    lengths = edge_stats(c, to_user);
    rep.quality_min = quality_min(c);
    out = c.to_mesh();
    // The mesh was renumbered before the optimisation (which moves vertices
    // by fractions of an edge); the clean-up appends its few new vertices
    // and triangles at the end: renumber again only when they are many.
    if (c.stats.splits + c.stats.collapses > out.n_vertices() / 100) reorder_for_locality(out);
  }
  rep.acvt_time_s = std::chrono::duration<double>(Clock::now() - acvt_start).count();
  const auto check = out.check();
  COADAPT_VERIFY(check.ok, "remesh produced an invalid mesh: ", check.message);
  // "Could not reach the metric": more than 0.1 % of the edges a factor 2
  // outside the unit range, or fewer than 90 % of the edges in it. (A few
  // short edges where fixed corners or boundary points meet an anisotropic
  // metric are normal: at 10⁶ vertices the shortest is ≈ 0.2.)
  const double unit_fraction = lengths.n > 0 ? static_cast<double>(lengths.unit) / lengths.n : 0;
  if (!unrealisable && (lengths.far > std::max(1.0, 0.001 * lengths.n) || unit_fraction < 0.9)) {
    rep.status = RemeshStatus::Degraded;
    rep.message = detail::concat("edge lengths in [", lengths.min, ", ", lengths.max, "], ",
                                 100 * unit_fraction, " % unit, after ", rep.passes, " passes");
  }
  rep.time_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (report) *report = rep;
  return out;
}

int match_vertex_count(Mesh& mesh, const MetricField& metric, int target,
                       const RemeshOptions& options, RemeshReport* report) {
  const auto start = Clock::now();
  COADAPT_CHECK(target >= 3, "match_vertex_count: target ", target, " below 3 vertices");
  COADAPT_CHECK(options.density_correction > 0.5 && options.density_correction <= 2,
                "match_vertex_count: density correction ", options.density_correction,
                " outside (0.5, 2]");
  mesh.validate("match_vertex_count input");
  RemeshReport rep;
  if (mesh.n_vertices() != target) {
    const Scaled field(metric, options.density_correction);
    WorkMesh w(mesh, field);
    rep.count_adjustment = match_count(w, target, options.smoothing_sweeps);
    rep.splits = w.stats.splits, rep.collapses = w.stats.collapses;
    rep.flips = w.stats.flips, rep.moves = w.stats.moves;
    mesh = w.to_mesh();
    const auto check = mesh.check();
    COADAPT_VERIFY(check.ok, "match_vertex_count produced an invalid mesh: ", check.message);
    if (mesh.n_vertices() != target) {
      rep.status = RemeshStatus::Degraded;
      rep.message = detail::concat(mesh.n_vertices(), " vertices for the ", target,
                                   " asked: no more valid splits or collapses");
    }
  }
  rep.time_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (report) *report = rep;
  return mesh.n_vertices();
}

long delaunay_reconnect(Mesh& mesh, const MetricField& metric, int max_sweeps) {
  COADAPT_CHECK(max_sweeps >= 0, "delaunay_reconnect: negative sweep count ", max_sweeps);
  mesh.validate("delaunay_reconnect input");
  WorkMesh w(mesh, metric);
  const long flips = w.flip_sweeps(max_sweeps);
  if (flips == 0) return 0;
  mesh = w.to_mesh();
  const auto check = mesh.check();
  COADAPT_VERIFY(check.ok, "delaunay_reconnect produced an invalid mesh: ", check.message);
  return flips;
}

}  // namespace coadapt
