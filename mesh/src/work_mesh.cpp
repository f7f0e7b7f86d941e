#include "work_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "coadapt/common/error.hpp"

namespace coadapt::detail {

bool in_circumellipse(const Point2& a, const Point2& b, const Point2& c, const Point2& d,
                      const Tensor2& M) {
  const double ax = a[0] - d[0], ay = a[1] - d[1];
  const double bx = b[0] - d[0], by = b[1] - d[1];
  const double cx = c[0] - d[0], cy = c[1] - d[1];
  const double qa = M.quad(ax, ay), qb = M.quad(bx, by), qc = M.quad(cx, cy);
  // det [[a−d, q(a−d)], [b−d, q(b−d)], [c−d, q(c−d)]]: the lifted in-circle
  // determinant in the metric (the linear part's factor det M^{1/2} > 0 drops out).
  const double t1 = qa * (bx * cy - by * cx);
  const double t2 = qb * (cx * ay - cy * ax);
  const double t3 = qc * (ax * by - ay * bx);
  const double det = t1 + t2 + t3;
  const double mag = std::abs(t1) + std::abs(t2) + std::abs(t3);
  return det > 1e-10 * mag;
}

WorkMesh::WorkMesh(const Mesh& mesh, const MetricField& field, const VertexMetric* carried)
    : field_(field) {
  const int nv = mesh.n_vertices(), nt = mesh.n_triangles();
  p = mesh.points;
  kind = mesh.vertex_kinds;
  vmark = mesh.vertex_markers;
  hint.assign(nv, -1);
  if (carried && static_cast<int>(carried->metric.size()) == nv &&
      static_cast<int>(carried->hint.size()) == nv) {
    m = carried->metric;
    hint = carried->hint;
  } else {
    m.resize(nv);
    int h = -1;
    for (int i = 0; i < nv; ++i) {
      m[i] = field.at(p[i], h);
      hint[i] = h;
    }
  }
  vdead.assign(nv, 0);
  vtri.assign(nv, -1);
  touched.assign(nv, epoch);
  v = mesh.triangles;
  region = mesh.triangle_regions;
  region.resize(nt, 0);
  tdead.assign(nt, 0);
  nb.assign(nt, {-1, -1, -1});
  mk.assign(nt, {kNone, kNone, kNone});
  // Triangles around each vertex (compressed rows), then each edge's
  // neighbour among the triangles of its first vertex: linear time.
  std::vector<int> first(nv + 1, 0), around(3 * static_cast<std::size_t>(nt));
  for (const auto& tri : v)
    for (const int x : tri) ++first[x + 1];
  for (int i = 0; i < nv; ++i) first[i + 1] += first[i];
  {
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (int t = 0; t < nt; ++t)
      for (const int x : v[t]) {
        around[fill[x]++] = t;
        vtri[x] = t;
      }
  }
  // Edge (a, b) of triangle t: the other triangle with both, and its edge index.
  auto other = [&](int t, int a, int b, int& j) {
    for (int k = first[a]; k < first[a + 1]; ++k) {
      const int u = around[k];
      if (u == t) continue;
      const auto& y = v[u];
      if (y[0] != b && y[1] != b && y[2] != b) continue;
      for (j = 0; j < 3; ++j)
        if (y[j] != a && y[j] != b) return u;
    }
    return -1;
  };
  for (int t = 0; t < nt; ++t)
    for (int i = 0; i < 3; ++i) {
      if (nb[t][i] >= 0) continue;
      int j;
      const int u = other(t, v[t][(i + 1) % 3], v[t][(i + 2) % 3], j);
      if (u < 0) continue;
      nb[t][i] = 3 * u + j;
      nb[u][j] = 3 * t + i;
    }
  for (int e = 0; e < mesh.n_edges(); ++e) {
    const int a = mesh.edges[e][0], b = mesh.edges[e][1];
    for (int k = first[a]; k < first[a + 1]; ++k) {
      const int t = around[k];
      const int ia = local(t, a);
      if (v[t][(ia + 1) % 3] == b)
        mk[t][(ia + 2) % 3] = mesh.edge_markers[e];
      else if (v[t][(ia + 2) % 3] == b)
        mk[t][(ia + 1) % 3] = mesh.edge_markers[e];
    }
  }
  live_vertices_ = nv;
  live_triangles_ = nt;
}

VertexMetric WorkMesh::live_metric() const {
  VertexMetric out;
  out.metric.reserve(live_vertices_);
  out.hint.reserve(live_vertices_);
  for (std::size_t a = 0; a < p.size(); ++a)
    if (!vdead[a]) out.metric.push_back(m[a]), out.hint.push_back(hint[a]);
  return out;
}

void VertexMetric::renumber(const std::vector<int>& new_index) {
  std::vector<Tensor2> m(metric.size());
  std::vector<int> h(hint.size());
  for (std::size_t a = 0; a < new_index.size(); ++a)
    m[new_index[a]] = metric[a], h[new_index[a]] = hint[a];
  metric = std::move(m);
  hint = std::move(h);
}

double WorkMesh::quality(int t) const {
  const auto& x = v[t];
  return metric_quality(p[x[0]], p[x[1]], p[x[2]], m[x[0]], m[x[1]], m[x[2]]);
}

void WorkMesh::ball(int a, std::vector<int>& tris) const {
  tris.clear();
  const int t0 = vtri[a], i0 = local(t0, a);
  // Counter-clockwise from t0: all the way round for an interior vertex.
  // Edge j of the neighbour is the shared edge reversed, which tells where
  // a is in it without looking: (a, ·) = (v[j+1], v[j+2]) going round
  // counter-clockwise, (·, a) clockwise.
  int t = t0, i = i0;
  for (;;) {
    tris.push_back(t);
    const int n = nb[t][(i + 1) % 3];  // across edge (v[i+2], a)
    if (n < 0) break;
    t = n / 3;
    i = (n % 3 + 1) % 3;
    if (t == t0) return;
    if (tris.size() > 4096) throw InternalError("vertex ball does not close (corrupt mesh)");
  }
  // Open ball: the triangles clockwise from t0 to the other boundary edge
  // come first, in counter-clockwise order.
  const std::size_t ccw = tris.size();
  t = t0, i = i0;
  for (;;) {
    const int n = nb[t][(i + 2) % 3];  // across edge (a, v[i+1])
    if (n < 0) break;
    t = n / 3;
    i = (n % 3 + 2) % 3;
    tris.push_back(t);
    if (tris.size() > 4096) throw InternalError("vertex ball does not close (corrupt mesh)");
  }
  std::reverse(tris.begin() + ccw, tris.end());
  std::rotate(tris.begin(), tris.begin() + ccw, tris.end());
}

bool WorkMesh::find_edge(int a, int b, int& t_out, int& i_out) const {
  ball(a, scratch_);
  for (const int t : scratch_) {
    const auto& x = v[t];
    if (x[0] == b || x[1] == b || x[2] == b) {
      for (int i = 0; i < 3; ++i)
        if (x[i] != a && x[i] != b) {
          t_out = t;
          i_out = i;
          return true;
        }
    }
  }
  return false;
}

bool WorkMesh::segment_neighbours(int a, int& e1, int& e2) const {
  e1 = e2 = -1;
  ball(a, scratch_);
  for (const int t : scratch_) {
    const int i = local(t, a);
    // Edge (a, v[i+1]) is edge i+2; edge (v[i+2], a) is edge i+1.
    for (const auto& [edge, other] :
         {std::pair{(i + 2) % 3, (i + 1) % 3}, std::pair{(i + 1) % 3, (i + 2) % 3}}) {
      if (mk[t][edge] != vmark[a]) continue;
      const int x = v[t][other];
      if (e1 < 0)
        e1 = x;
      else if (x != e1 && e2 < 0)
        e2 = x;
    }
  }
  return e1 >= 0 && e2 >= 0;
}

bool WorkMesh::keeps_curve_resolved(int a, int b) const {
  int e1, e2;
  if (!segment_neighbours(a, e1, e2)) return true;
  const int e = e1 == b ? e2 : e1;  // a's neighbour on the other side
  // The turn at x of the path from the neighbour of x other than `from`
  // (when x is a curve point) to x to `to`.
  const auto turn = [&](int x, int from, int to) {
    int n1, n2;
    if (kind[x] != VertexKind::Boundary || !segment_neighbours(x, n1, n2)) return 0.0;
    const int n = n1 == from ? n2 : n1;
    return turning_angle(p[n], p[x], p[to]);
  };
  return turn(b, a, e) <= kMaxCurveTurn && turn(e, a, b) <= kMaxCurveTurn;
}

Point2 WorkMesh::boundary_point(int a, int b, double s) const {
  const auto beyond = [&](int x, int from) -> const Point2* {
    int e1, e2;
    if (kind[x] != VertexKind::Boundary || !segment_neighbours(x, e1, e2)) return nullptr;
    const int y = e1 == from ? e2 : e1;
    return y != from ? &p[y] : nullptr;
  };
  return boundary_arc_point(beyond(a, b), p[a], p[b], beyond(b, a), s);
}

int WorkMesh::new_triangle() {
  int t;
  if (!free_t_.empty()) {
    t = free_t_.back();
    free_t_.pop_back();
    tdead[t] = 0;
  } else {
    t = static_cast<int>(v.size());
    v.push_back({0, 0, 0});
    nb.push_back({-1, -1, -1});
    mk.push_back({kNone, kNone, kNone});
    region.push_back(0);
    tdead.push_back(0);
  }
  ++live_triangles_;
  return t;
}

int WorkMesh::new_vertex(const Point2& x, const Tensor2& metric, int hint_from) {
  int a;
  if (!free_v_.empty()) {
    a = free_v_.back();
    free_v_.pop_back();
    vdead[a] = 0;
    p[a] = x;
    m[a] = metric;
    hint[a] = hint[hint_from];
  } else {
    a = static_cast<int>(p.size());
    p.push_back(x);
    m.push_back(metric);
    kind.push_back(VertexKind::Interior);
    vmark.push_back(0);
    hint.push_back(hint[hint_from]);
    vtri.push_back(-1);
    vdead.push_back(0);
    touched.push_back(epoch);
  }
  touch(a);
  ++live_vertices_;
  return a;
}

bool WorkMesh::split(int t, int i) {
  const int c = v[t][i], a = v[t][(i + 1) % 3], b = v[t][(i + 2) % 3];
  const int nbc = nb[t][(i + 1) % 3], nca = nb[t][(i + 2) % 3], nab = nb[t][i];
  const int eab = mk[t][i], ebc = mk[t][(i + 1) % 3], eca = mk[t][(i + 2) % 3];
  const int t2 = nab >= 0 ? nab / 3 : -1, j = nab >= 0 ? nab % 3 : 0;
  const int d = t2 >= 0 ? v[t2][j] : -1;
  const int nad = t2 >= 0 ? nb[t2][(j + 1) % 3] : -1, ndb = t2 >= 0 ? nb[t2][(j + 2) % 3] : -1;
  const int ead = t2 >= 0 ? mk[t2][(j + 1) % 3] : kNone,
            edb = t2 >= 0 ? mk[t2][(j + 2) % 3] : kNone;

  // The metric midpoint: where the metric length from a is half the edge's,
  // with the length density interpolated linearly between the endpoints.
  const double ex = p[b][0] - p[a][0], ey = p[b][1] - p[a][1];
  const double la = std::sqrt(m[a].quad(ex, ey)), lb = std::sqrt(m[b].quad(ex, ey));
  double s = 0.5;
  if (std::abs(lb - la) > 1e-9 * (la + lb)) {
    const double dl = lb - la;
    s = (-la + std::sqrt(la * la + 0.5 * dl * (la + lb))) / dl;
    s = std::clamp(s, 0.2, 0.8);
  }
  const Point2 x = eab != kNone ? on_reference(boundary_point(a, b, s), eab, std::hypot(ex, ey))
                                : Point2{p[a][0] + s * ex, p[a][1] + s * ey};
  if (orient2d(p[c], p[a], x) <= 0 || orient2d(p[c], x, p[b]) <= 0) return false;
  if (t2 >= 0 && (orient2d(p[d], p[b], x) <= 0 || orient2d(p[d], x, p[a]) <= 0)) return false;

  const Tensor2 mx = field_.at(x, hint[a]);
  const int w = new_vertex(x, mx, a);
  kind[w] = eab != kNone ? VertexKind::Boundary : VertexKind::Interior;
  vmark[w] = eab != kNone ? eab : 0;
  const int T0 = t, T1 = new_triangle();
  const int T2 = t2, T3 = t2 >= 0 ? new_triangle() : -1;
  region[T1] = region[T0];
  v[T0] = {c, a, w};
  nb[T0] = {T3 >= 0 ? 3 * T3 + 0 : -1, 3 * T1 + 2, nca};
  mk[T0] = {eab, kNone, eca};
  v[T1] = {c, w, b};
  nb[T1] = {T2 >= 0 ? 3 * T2 + 0 : -1, nbc, 3 * T0 + 1};
  mk[T1] = {eab, ebc, kNone};
  link(nca, 3 * T0 + 2);
  link(nbc, 3 * T1 + 1);
  vtri[c] = vtri[a] = vtri[w] = T0;
  vtri[b] = T1;
  if (T2 >= 0) {
    region[T3] = region[T2];
    v[T2] = {d, b, w};
    nb[T2] = {3 * T1 + 0, 3 * T3 + 2, ndb};
    mk[T2] = {eab, kNone, edb};
    v[T3] = {d, w, a};
    nb[T3] = {3 * T0 + 0, nad, 3 * T2 + 1};
    mk[T3] = {eab, ead, kNone};
    link(ndb, 3 * T2 + 2);
    link(nad, 3 * T3 + 1);
    vtri[d] = T2;
    touch(d);
  }
  touch(a), touch(b), touch(c);
  ++stats.splits;
  return true;
}

bool WorkMesh::collapse(int a, int b, double max_length, double min_quality_ratio) {
  if (kind[a] == VertexKind::Corner) return false;
  int te, ie;
  if (!find_edge(a, b, te, ie)) return false;
  const int eab = mk[te][ie];
  if (kind[a] == VertexKind::Boundary) {
    if (eab == kNone || eab != vmark[a]) return false;
    if (!keeps_curve_resolved(a, b)) return false;
  } else if (eab != kNone) {
    return false;
  }
  std::vector<int>& ball_a = ball_a_;
  ball(a, ball_a);
  // Link condition: the common neighbours of a and b are exactly the
  // opposite vertices of the triangles on edge (a, b).
  std::vector<int>& ring_a = ring_a_;
  std::vector<int>& ring_b = ring_b_;
  std::vector<int>& ball_b = ball_b_;
  ring_a.clear();
  ring_b.clear();
  int n_shared_tris = 0;
  for (const int t : ball_a) {
    bool has_b = false;
    for (const int x : v[t]) {
      if (x == b) has_b = true;
      if (x != a) ring_a.push_back(x);
    }
    n_shared_tris += has_b;
  }
  ball(b, ball_b);
  for (const int t : ball_b)
    for (const int x : v[t])
      if (x != b) ring_b.push_back(x);
  std::sort(ring_a.begin(), ring_a.end());
  ring_a.erase(std::unique(ring_a.begin(), ring_a.end()), ring_a.end());
  std::sort(ring_b.begin(), ring_b.end());
  ring_b.erase(std::unique(ring_b.begin(), ring_b.end()), ring_b.end());
  int common = 0;
  for (std::size_t i = 0, j = 0; i < ring_a.size() && j < ring_b.size();) {
    if (ring_a[i] < ring_b[j])
      ++i;
    else if (ring_a[i] > ring_b[j])
      ++j;
    else {
      if (ring_a[i] != b) ++common;
      ++i;
      ++j;
    }
  }
  if (common != n_shared_tris) return false;

  // Geometry and quality of the triangles that keep a (renamed b).
  double old_min = INFINITY, new_min = INFINITY;
  for (const int t : ball_a) {
    old_min = std::min(old_min, quality(t));
    const int i = local(t, a);
    const int x1 = v[t][(i + 1) % 3], x2 = v[t][(i + 2) % 3];
    if (x1 == b || x2 == b) {
      // A removed triangle: its two other edges must not both be marked.
      const int ebx = mk[t][i];  // edge (x1, x2) contains b
      const int eax = x1 == b ? mk[t][(i + 1) % 3] : mk[t][(i + 2) % 3];
      if (ebx != kNone && eax != kNone) return false;
      continue;
    }
    if (orient2d(p[b], p[x1], p[x2]) <= 0) return false;
    if (length(b, x1) > max_length || length(b, x2) > max_length) return false;
    new_min = std::min(new_min, metric_quality(p[b], p[x1], p[x2], m[b], m[x1], m[x2]));
  }
  if (new_min < min_quality_ratio * old_min) return false;

  // Commit: unlink the removed triangles, then rename a to b.
  int keep = -1;
  for (const int t : ball_a) {
    const int i = local(t, a);
    const int x1 = v[t][(i + 1) % 3], x2 = v[t][(i + 2) % 3];
    if (x1 != b && x2 != b) {
      keep = t;
      continue;
    }
    const int c = x1 == b ? x2 : x1;
    // Edge (a, c) and edge (b, c) of the removed triangle.
    const int ib = local(t, b);
    const int n_ac = nb[t][ib], n_bc = nb[t][i];
    const int merged = mk[t][i] != kNone ? mk[t][i] : mk[t][ib];
    if (n_ac >= 0) {
      nb[n_ac / 3][n_ac % 3] = n_bc;
      mk[n_ac / 3][n_ac % 3] = merged;
    }
    if (n_bc >= 0) {
      nb[n_bc / 3][n_bc % 3] = n_ac;
      mk[n_bc / 3][n_bc % 3] = merged;
    }
    vtri[c] = n_ac >= 0 ? n_ac / 3 : n_bc / 3;
    if (n_bc >= 0) vtri[b] = n_bc / 3;
    tdead[t] = 1;
    free_t_.push_back(t);
    --live_triangles_;
  }
  for (const int t : ball_a) {
    if (tdead[t]) continue;
    v[t][local(t, a)] = b;
  }
  if (keep >= 0) vtri[b] = keep;
  for (const int x : ring_a) touch(x);
  vdead[a] = 1;
  free_v_.push_back(a);
  --live_vertices_;
  ++stats.collapses;
  return true;
}

bool WorkMesh::flip_if_better(int t, int i) {
  if (mk[t][i] != kNone || nb[t][i] < 0) return false;
  const int c = v[t][i], a = v[t][(i + 1) % 3], b = v[t][(i + 2) % 3];
  const int t2 = nb[t][i] / 3, j = nb[t][i] % 3;
  const int d = v[t2][j];
  // The mean metric of the quadrilateral (unscaled: the test is invariant under scaling M).
  const Tensor2 mbar = m[a] + m[b] + m[c] + m[d];
  if (!in_circumellipse(p[c], p[a], p[b], p[d], mbar)) return false;
  if (orient2d(p[c], p[a], p[d]) <= 0 || orient2d(p[d], p[b], p[c]) <= 0) return false;
  const int nbc = nb[t][(i + 1) % 3], nca = nb[t][(i + 2) % 3];
  const int ebc = mk[t][(i + 1) % 3], eca = mk[t][(i + 2) % 3];
  const int nad = nb[t2][(j + 1) % 3], ndb = nb[t2][(j + 2) % 3];
  const int ead = mk[t2][(j + 1) % 3], edb = mk[t2][(j + 2) % 3];
  v[t] = {c, a, d};
  nb[t] = {nad, 3 * t2 + 1, nca};
  mk[t] = {ead, kNone, eca};
  v[t2] = {d, b, c};
  nb[t2] = {nbc, 3 * t + 1, ndb};
  mk[t2] = {ebc, kNone, edb};
  link(nad, 3 * t + 0);
  link(nca, 3 * t + 2);
  link(nbc, 3 * t2 + 0);
  link(ndb, 3 * t2 + 2);
  vtri[a] = vtri[c] = vtri[d] = t;
  vtri[b] = t2;
  touch(a), touch(b), touch(c), touch(d);
  ++stats.flips;
  return true;
}

long WorkMesh::flip_sweeps(int max_sweeps, int since) {
  std::vector<int>& active = active_;  // members: no allocation (and page faults) per call
  std::vector<int>& next = next_;
  active.clear();
  next.clear();
  stamp_.resize(v.size(), 0);
  const int initial = ++stamp_counter_;  // the triangles of the first sweep
  for (int t = 0; t < n_triangle_slots(); ++t)
    if (!tdead[t] && (since <= 0 || touched[v[t][0]] >= since || touched[v[t][1]] >= since ||
                      touched[v[t][2]] >= since)) {
      active.push_back(t);
      stamp_[t] = initial;
    }
  long total = 0;
  for (int sweep = 0; sweep < max_sweeps && !active.empty(); ++sweep) {
    const int mark = ++stamp_counter_;
    next.clear();
    auto queue = [&](int t) {
      if (stamp_.size() < v.size()) stamp_.resize(v.size(), 0);
      if (stamp_[t] != mark) {
        stamp_[t] = mark;
        next.push_back(t);
      }
    };
    for (const int t : active) {
      if (tdead[t]) continue;
      for (int i = 0; i < 3; ++i) {
        const int n = nb[t][i];
        // First sweep: an edge between two of its triangles is tested once.
        if (n < 0 || (sweep == 0 && n / 3 < t && stamp_[n / 3] == initial)) continue;
        const int t2 = n / 3;
        if (flip_if_better(t, i)) {
          ++total;
          queue(t);
          queue(t2);
          break;  // t changed: its edges are tested again next sweep
        }
      }
    }
    std::swap(active, next);
  }
  return total;
}

bool WorkMesh::move(int a, const Point2& x, const std::vector<int>& ball_tris, double min_quality,
                    std::vector<double>* new_quality) {
  for (const int t : ball_tris) {
    const int i = local(t, a);
    if (orient2d(x, p[v[t][(i + 1) % 3]], p[v[t][(i + 2) % 3]]) <= 0) return false;
  }
  Tensor2 mx = m[a];
  if (new_quality) new_quality->clear();
  if (min_quality >= 0) {
    int h = hint[a];
    mx = field_.at(x, h);
    for (const int t : ball_tris) {
      const int i = local(t, a);
      const int x1 = v[t][(i + 1) % 3], x2 = v[t][(i + 2) % 3];
      const double q = metric_quality(x, p[x1], p[x2], mx, m[x1], m[x2]);
      if (q < min_quality) return false;
      if (new_quality) new_quality->push_back(q);
    }
    hint[a] = h;
  } else {
    mx = field_.at(x, hint[a]);
    if (new_quality)
      for (const int t : ball_tris) {
        const int i = local(t, a);
        const int x1 = v[t][(i + 1) % 3], x2 = v[t][(i + 2) % 3];
        new_quality->push_back(metric_quality(x, p[x1], p[x2], mx, m[x1], m[x2]));
      }
  }
  p[a] = x;
  m[a] = mx;
  touch(a);
  for (const int t : ball_tris)
    for (const int y : v[t]) touch(y);
  ++stats.moves;
  return true;
}

void WorkMesh::reserve(int n_vertices) {
  const std::size_t nv = n_vertices, nt = 2 * nv + 16;
  p.reserve(nv), m.reserve(nv), kind.reserve(nv), vmark.reserve(nv), hint.reserve(nv);
  vtri.reserve(nv), vdead.reserve(nv), touched.reserve(nv);
  v.reserve(nt), nb.reserve(nt), mk.reserve(nt), region.reserve(nt), tdead.reserve(nt);
}

Mesh WorkMesh::to_mesh() const {
  Mesh out;
  out.points.reserve(live_vertices_);
  out.vertex_kinds.reserve(live_vertices_);
  out.vertex_markers.reserve(live_vertices_);
  out.triangles.reserve(live_triangles_);
  out.triangle_regions.reserve(live_triangles_);
  std::vector<int> id(p.size(), -1);
  for (std::size_t a = 0; a < p.size(); ++a) {
    if (vdead[a]) continue;
    id[a] = out.n_vertices();
    out.points.push_back(p[a]);
    out.vertex_kinds.push_back(kind[a]);
    out.vertex_markers.push_back(vmark[a]);
  }
  for (std::size_t t = 0; t < v.size(); ++t) {
    if (tdead[t]) continue;
    out.triangles.push_back({id[v[t][0]], id[v[t][1]], id[v[t][2]]});
    out.triangle_regions.push_back(region[t]);
    for (int i = 0; i < 3; ++i) {
      if (mk[t][i] == kNone) continue;
      const int n = nb[t][i];
      if (n >= 0 && n / 3 < static_cast<int>(t)) continue;
      out.edges.push_back({id[v[t][(i + 1) % 3]], id[v[t][(i + 2) % 3]]});
      out.edge_markers.push_back(mk[t][i]);
    }
  }
  return out;
}

}  // namespace coadapt::detail
