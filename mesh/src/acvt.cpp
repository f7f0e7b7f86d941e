// Anisotropic centroidal Voronoi tessellation (Du & Wang) on a triangulation.
//
// The Voronoi region V_i of each generator is approximated on the current
// triangulation: in triangle K, with M the mean of K's vertex metrics, the
// region of vertex i is K clipped by the metric bisectors with K's two other
// vertices. For K non-obtuse in M (97 % of the triangles of a unit mesh)
// that is the quadrilateral (z_i, m_ij, c_K, m_ik), c_K the metric
// circumcentre; for K obtuse, two triangles and a pentagon
// (voronoi_regions.hpp). Both have closed-form moments; in a constant
// metric they are exactly the metric-space Voronoi diagram of the Delaunay
// triangulation.
// A_i = ∫ρM, b_i = ∫ρMx and E are integrated exactly for M constant on K.
// Lloyd moves z_i to A_i⁻¹b_i (along its boundary curve for boundary generators);
// the accelerated variant is L-BFGS on E with g_i = 2(A_i z_i − b_i),
// preconditioned by the Lloyd block-diagonal (2A_i)⁻¹, so that its first
// step is the Lloyd step.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "voronoi_regions.hpp"
#include "work_mesh.hpp"

namespace coadapt {

namespace {

using detail::WorkMesh;
using Clock = std::chrono::steady_clock;

/// A vertex's metric is sampled again once it moved this share of a unit edge.
constexpr double kResampleShare = 0.05;

/// The optimisation state: the field metric at the vertices, the movable vertices.
class Acvt {
 public:
  Acvt(WorkMesh& w, const AcvtOptions& o) : w_(w), o_(o), fm_(w.m), sampled_at_(w.p) {
    classify();
    if (o_.isotropic)
      for (auto& m : w_.m) m = Tensor2{};  // Euclidean Delaunay reconnection
    else if (o_.connectivity) {
      connectivity_hint_.assign(w_.n_vertex_slots(), 0);
      for (int a = 0; a < w_.n_vertex_slots(); ++a)
        if (!w_.vdead[a]) w_.m[a] = o_.connectivity->at(w_.p[a], connectivity_hint_[a]);
    }
  }

  /// A_i = ∫_{V_i} ρM, b_i = ∫_{V_i} ρMx and E over the Voronoi regions
  /// approximated on the current triangulation: the region of vertex i in
  /// triangle K is K clipped by the metric bisectors with its two other
  /// vertices (M the mean of K's vertex metrics, constant on K). Returns E.
  double accumulate() {
    const int n = w_.n_vertex_slots();
    A_.assign(n, Tensor2{0, 0, 0});
    b_.assign(n, {0, 0});
    double e = 0;
    for (int t = 0; t < w_.n_triangle_slots(); ++t)
      if (w_.alive(t)) e += add_shares(t);
    return e;
  }

  /// The line search's function value at trial positions: NaN as soon as
  /// a triangle is not positively oriented (exact), in the same sweep over
  /// the triangles. kWithRegions: also the regions' moments (as
  /// accumulate()), for a step after which nothing changes the regions,
  /// whose accepted trial then needs no second sweep.
  template <bool kWithRegions>
  double energy_if_valid() {
    if constexpr (kWithRegions) {
      const int n = w_.n_vertex_slots();
      A_.assign(n, Tensor2{0, 0, 0});
      b_.assign(n, {0, 0});
    }
    double e = 0;
    for (int t = 0; t < w_.n_triangle_slots(); ++t) {
      if (!w_.alive(t)) continue;
      const auto& x = w_.v[t];
      if (orient2d(w_.p[x[0]], w_.p[x[1]], w_.p[x[2]]) <= 0) return std::nan("");
      e += add_shares<!kWithRegions>(t);
    }
    return e;
  }

  /// Adds the shares of triangle t to its vertices. Non-obtuse in M (the
  /// usual case in a near-unit mesh): vertex i's region is the quadrilateral
  /// (z_i, m_ij, c, m_ik), m the edge midpoints and c the metric circumcentre,
  /// in closed form (below); obtuse, the closed form of detail::obtuse_regions.
  /// Returns K's energy; kEnergyOnly: adds nothing to the vertices.
  template <bool kEnergyOnly = false>
  double add_shares(int t) {
    const auto& x = w_.v[t];
    Tensor2 M = (1.0 / 3) * (fm_[x[0]] + fm_[x[1]] + fm_[x[2]]);
    double rho = 1;
    if (o_.isotropic) {
      rho = M.det();
      M = Tensor2{};
    }
    const Point2* P[3] = {&w_.p[x[0]], &w_.p[x[1]], &w_.p[x[2]]};
    const Point2& P0 = *P[0];
    const double d1x = (*P[1])[0] - P0[0], d1y = (*P[1])[1] - P0[1];
    const double d2x = (*P[2])[0] - P0[0], d2y = (*P[2])[1] - P0[1];
    const double r1x = M.m11 * d1x + M.m12 * d1y, r1y = M.m12 * d1x + M.m22 * d1y;  // M d1
    const double r2x = M.m11 * d2x + M.m12 * d2y, r2y = M.m12 * d2x + M.m22 * d2y;  // M d2
    const double q1 = d1x * r1x + d1y * r1y, q2 = d2x * r2x + d2y * r2y,
                 q12 = d1x * r2x + d1y * r2y;
    // Angles in M: at P0 d1ᵀMd2, at P1 (P0−P1)ᵀM(P2−P1) = q1 − q12, at P2 q2 − q12.
    if (q12 >= 0 && q1 - q12 >= 0 && q2 - q12 >= 0) {
      // c = P0 + y with 2 (M d_k)ᵀ y = d_kᵀ M d_k; R² = yᵀMy.
      const double det = r1x * r2y - r1y * r2x;
      if (!(det > 0)) return 0;
      const double yx = 0.5 * (r2y * q1 - r1y * q2) / det, yy = 0.5 * (r1x * q2 - r2x * q1) / det;
      const Point2 c{P0[0] + yx, P0[1] + yy};
      const double R2 = M.quad(yx, yy);
      // Edge e = (P_e, P_e+1): q_e = its squared metric length, D_e = twice
      // the area of (P_e, m_e, c) = of (P_e+1, c, m_e). With u = m_ij − z,
      // w = c − z: uᵀMw = q_ij/4 (c is equidistant), so for the triangle
      // (z, m_ij, c) M : ∫(y−z)(y−z)ᵀ = (D/24)(q(u) + q(w) + q(u+w)) = (D/24)(q_ij + 2R²).
      const double q[3] = {q1, q1 + q2 - 2 * q12, q2};
      double D[3];
      for (int e = 0; e < 3; ++e) {
        const Point2& a = *P[e];
        const Point2& b = *P[(e + 1) % 3];
        D[e] = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
      }
      if constexpr (kEnergyOnly) {
        // Each edge's D appears for both of its vertices.
        double e24 = 0;
        for (int e = 0; e < 3; ++e) e24 += 2 * D[e] * (q[e] + 2 * R2);
        return (rho / 24) * e24;
      }
      double e_total = 0;
      for (int i = 0; i < 3; ++i) {
        const int k = (i + 2) % 3;
        const double dij = D[i], dki = D[k], a2 = dij + dki;
        if (!(a2 > 0)) continue;
        const Point2& z = *P[i];
        const Point2& pj = *P[(i + 1) % 3];
        const Point2& pk = *P[k];
        const double wx = c[0] - z[0], wy = c[1] - z[1];
        // ∫(y − z) over the two triangles, times 6: D (u + w) + D' (w + v).
        const double sx6 = dij * (0.5 * (pj[0] - z[0]) + wx) + dki * (wx + 0.5 * (pk[0] - z[0]));
        const double sy6 = dij * (0.5 * (pj[1] - z[1]) + wy) + dki * (wy + 0.5 * (pk[1] - z[1]));
        e_total +=
            commit(x[i], z, M, rho, a2, sx6, sy6, dij * (q[i] + 2 * R2) + dki * (q[k] + 2 * R2));
      }
      return e_total;
    }
    // Obtuse in M at exactly one vertex o: the closed form of
    // detail::obtuse_regions, else (degenerate) K clipped by the bisectors.
    const int o = q12 < 0 ? 0 : q1 - q12 < 0 ? 1 : 2;
    detail::RegionMoments mo[3];
    if (!detail::obtuse_regions(*P[o], *P[(o + 1) % 3], *P[(o + 2) % 3], M, mo[o], mo[(o + 1) % 3],
                                mo[(o + 2) % 3]))
      for (int i = 0; i < 3; ++i)
        mo[i] = detail::clipped_region(*P[i], *P[(i + 1) % 3], *P[(i + 2) % 3], M);
    double e_total = 0;
    for (int i = 0; i < 3; ++i) {
      if (!(mo[i].a2 > 0)) continue;
      const double e24 = mo[i].energy24(M);
      if constexpr (kEnergyOnly)
        e_total += (rho / 24) * e24;
      else
        e_total += commit(x[i], *P[i], M, rho, mo[i].a2, mo[i].sx6, mo[i].sy6, e24);
    }
    return e_total;
  }

  /// Adds a region to vertex a: twice its area a2, six times its first
  /// moment about z (sx6, sy6), and 24 × M : its second moment about z.
  /// Returns the region's energy.
  double commit(int a, const Point2& z, const Tensor2& M, double rho, double a2, double sx6,
                double sy6, double energy24) {
    const double area = 0.5 * a2;
    const double e = (rho / 24) * energy24;
    A_[a] = A_[a] + (rho * area) * M;
    // ∫ρMy = ρM (area z + ∫(y − z)).
    const double fx = area * z[0] + sx6 / 6, fy = area * z[1] + sy6 / 6;
    b_[a][0] += rho * (M.m11 * fx + M.m12 * fy);
    b_[a][1] += rho * (M.m12 * fx + M.m22 * fy);
    return e;
  }

  /// The constrained centroid of vertex a (its energy minimiser with the
  /// current regions): free for interior vertices, on the segment line for
  /// boundary ones. False when A_i is singular.
  bool centroid(int a, Point2& c) const {
    const Tensor2& A = A_[a];
    if (!(A.det() > 0)) return false;
    if (w_.kind[a] == VertexKind::Interior) {
      const Tensor2 Ai = inverse(A);
      c = {Ai.m11 * b_[a][0] + Ai.m12 * b_[a][1], Ai.m12 * b_[a][0] + Ai.m22 * b_[a][1]};
      return true;
    }
    const auto& d = dir_[a];
    const Point2& z = w_.p[a];
    const double rx = b_[a][0] - (A.m11 * z[0] + A.m12 * z[1]);
    const double ry = b_[a][1] - (A.m12 * z[0] + A.m22 * z[1]);
    const double t = (d[0] * rx + d[1] * ry) / A.quad(d[0], d[1]);
    c = {z[0] + t * d[0], z[1] + t * d[1]};
    return true;
  }

  /// Where boundary vertex a, at z, lands when moved to x along its
  /// segment direction: on its boundary curve (`curve_point`), with its
  /// segment neighbours at `at(e)`. Interior vertices land at x.
  template <class At>
  Point2 land(int a, const Point2& z, const Point2& x, At at) const {
    if (w_.kind[a] != VertexKind::Boundary) return x;
    const Point2 &e1 = at(seg_[a][0]), &e2 = at(seg_[a][1]);
    return w_.on_reference(detail::curve_point(e1, z, e2, x), w_.vmark[a],
                           0.5 * std::hypot(e2[0] - e1[0], e2[1] - e1[1]));
  }

  /// Moves a to x if its ball stays positively oriented (exact).
  bool try_move(int a, const Point2& x) {
    w_.ball(a, ball_);
    for (const int t : ball_) {
      const int i = w_.local(t, a);
      if (orient2d(x, w_.p[w_.v[t][(i + 1) % 3]], w_.p[w_.v[t][(i + 2) % 3]]) <= 0) return false;
    }
    w_.p[a] = x;
    refresh_metric(a);
    return true;
  }

  /// The field's metric at a's new position, unless a moved less than 5 %
  /// of a unit edge since it was last sampled. A graded metric changes by at
  /// most a factor β (≈ 1.3–2) per unit length, i.e. by ≤ 3.5 % over such a
  /// move, below what the regions' shapes respond to (docs/design.md).
  void refresh_metric(int a) {
    const double dx = w_.p[a][0] - sampled_at_[a][0], dy = w_.p[a][1] - sampled_at_[a][1];
    if (fm_[a].quad(dx, dy) < kResampleShare * kResampleShare) return;
    fm_[a] = w_.metric_at(w_.p[a], a);
    sampled_at_[a] = w_.p[a];
    w_.m[a] = o_.isotropic      ? Tensor2{}
              : o_.connectivity ? o_.connectivity->at(w_.p[a], connectivity_hint_[a])
                                : fm_[a];
    w_.touched[a] = w_.epoch;
  }

  /// Metric Delaunay flips (Euclidean in the isotropic case) where a vertex
  /// moved by kResampleShare of a unit edge or more since the last
  /// reconnection (its metric was sampled again): smaller moves cannot
  /// change the criterion but for nearly cocircular quadruples, where either
  /// diagonal will do.
  long reconnect() {
    const long flips = w_.flip_sweeps(8, w_.epoch);
    ++w_.epoch;
    return flips;
  }

  WorkMesh& w_;
  const AcvtOptions& o_;
  std::vector<Tensor2> fm_;         ///< the field's metric at the vertices
  std::vector<Point2> sampled_at_;  ///< where fm_ was sampled
  std::vector<Tensor2> A_;
  std::vector<std::array<double, 2>> b_;
  std::vector<int> movable_;                ///< vertices that move
  std::vector<std::array<double, 2>> dir_;  ///< segment direction of boundary vertices
  std::vector<std::array<int, 2>> seg_;     ///< segment neighbours of boundary vertices
  std::vector<char> movable_flag_;          ///< per vertex slot: in movable_
  std::vector<int> ball_;
  std::vector<int> connectivity_hint_;  ///< point-location hints in o_.connectivity

 private:
  void classify() {
    dir_.assign(w_.n_vertex_slots(), {0, 0});
    seg_.assign(w_.n_vertex_slots(), {-1, -1});
    movable_flag_.assign(w_.n_vertex_slots(), 0);
    for (int a = 0; a < w_.n_vertex_slots(); ++a) {
      if (w_.vdead[a] || w_.kind[a] == VertexKind::Corner) continue;
      if (w_.kind[a] == VertexKind::Boundary) {
        // Direction of its segment, from the two neighbours on it.
        int e1, e2;
        if (!w_.segment_neighbours(a, e1, e2)) continue;  // cannot tell the segment: keep it fixed
        double dx = w_.p[e2][0] - w_.p[e1][0], dy = w_.p[e2][1] - w_.p[e1][1];
        const double l = std::hypot(dx, dy);
        dir_[a] = {dx / l, dy / l};
        seg_[a] = {e1, e2};
      }
      movable_.push_back(a);
      movable_flag_[a] = 1;
    }
  }
};

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// One Gauss–Seidel Lloyd sweep: every movable generator towards the centroid
/// of its region (halving the step while it would invert a triangle).
void lloyd_sweep(Acvt& s, AcvtReport& r) {
  for (const int a : s.movable_) {
    Point2 c;
    if (!s.centroid(a, c)) continue;
    const Point2 z = s.w_.p[a];
    bool moved = false;
    const auto at = [&s](int v) -> const Point2& { return s.w_.p[v]; };
    for (const double alpha : {1.0, 0.5, 0.25}) {
      if (s.try_move(
              a, s.land(a, z, {z[0] + alpha * (c[0] - z[0]), z[1] + alpha * (c[1] - z[1])}, at))) {
        moved = true;
        break;
      }
    }
    moved ? ++r.moves : ++r.rejected_moves;
  }
}

void lloyd(Acvt& s, const AcvtOptions& o, AcvtReport& r, Clock::time_point start) {
  for (int it = 0; it < o.iterations; ++it) {
    lloyd_sweep(s, r);
    if (o.reconnect) s.reconnect();
    r.energy.push_back(s.accumulate());
    r.seconds.push_back(since(start));
  }
}

/// L-BFGS on the energy, preconditioned by Lloyd's block-diagonal
/// Hessian (2 A_i)⁻¹, with an Armijo backtracking line search that also
/// rejects any step inverting a triangle. Its first step is a Lloyd step.
/// The initial inverse Hessian of the later ones is γ (2 A_i)⁻¹ with
/// γ = sᵀy / yᵀ(2A)⁻¹y from the last correction pair (Nocedal & Wright's
/// scaling, on the preconditioner): Lloyd's 2A_i over-estimates the
/// curvature (it ignores that the region moves with its generator), and γ
/// comes out at 1.5–3.5 (the scaled iteration is the faster one; docs/design.md).
void lbfgs(Acvt& s, const AcvtOptions& o, AcvtReport& r, Clock::time_point start) {
  auto& w = s.w_;
  const auto& mv = s.movable_;
  // Coordinates: 2 per interior vertex, 1 (along the segment) per boundary vertex.
  std::vector<int> first(mv.size() + 1, 0);
  for (std::size_t k = 0; k < mv.size(); ++k)
    first[k + 1] = first[k] + (w.kind[mv[k]] == VertexKind::Interior ? 2 : 1);
  const int n = first.back();
  auto gradient = [&](std::vector<double>& g) {
    g.resize(n);  // every coordinate is written below
    for (std::size_t k = 0; k < mv.size(); ++k) {
      const int a = mv[k];
      const auto& A = s.A_[a];
      const auto& z = w.p[a];
      const double gx = 2 * (A.m11 * z[0] + A.m12 * z[1] - s.b_[a][0]);
      const double gy = 2 * (A.m12 * z[0] + A.m22 * z[1] - s.b_[a][1]);
      if (first[k + 1] - first[k] == 2) {
        g[first[k]] = gx;
        g[first[k] + 1] = gy;
      } else {
        g[first[k]] = s.dir_[a][0] * gx + s.dir_[a][1] * gy;
      }
    }
  };
  // q ← H0 q with H0 = (2 A_i)⁻¹ per vertex (identity-scaled where A_i is empty).
  auto precondition = [&](std::vector<double>& q) {
    for (std::size_t k = 0; k < mv.size(); ++k) {
      const int a = mv[k];
      const auto& A = s.A_[a];
      if (!(A.det() > 0)) {
        for (int j = first[k]; j < first[k + 1]; ++j) q[j] = 0;
        continue;
      }
      if (first[k + 1] - first[k] == 2) {
        const Tensor2 Ai = inverse(A);
        const double x = q[first[k]], y = q[first[k] + 1];
        q[first[k]] = 0.5 * (Ai.m11 * x + Ai.m12 * y);
        q[first[k] + 1] = 0.5 * (Ai.m12 * x + Ai.m22 * y);
      } else {
        q[first[k]] /= 2 * A.quad(s.dir_[a][0], s.dir_[a][1]);
      }
    }
  };
  auto dot = [](const std::vector<double>& x, const std::vector<double>& y) {
    double d = 0;
    for (std::size_t i = 0; i < x.size(); ++i) d += x[i] * y[i];
    return d;
  };

  std::deque<std::vector<double>> S, Y;
  std::vector<std::vector<double>> spare;
  auto take_spare = [&]() {
    std::vector<double> v;
    if (!spare.empty()) {
      v = std::move(spare.back());
      spare.pop_back();
    }
    v.resize(n);
    return v;
  };
  std::deque<double> rho;
  std::vector<double> g, g_new, d(n), q;
  double f = r.energy.back();
  gradient(g);
  std::vector<Point2> base(w.n_vertex_slots());
  std::vector<double> y_preconditioned;
  double gamma = 1;  // the scaling of the initial inverse Hessian
  for (int it = 0; it < o.iterations; ++it) {
    // Two-loop recursion. Memory-bound at 10⁶ vertices: each update of q
    // is fused with the dot product the next step needs (the same sums in
    // the same order, so the same result as separate passes).
    q = g;
    const int m = static_cast<int>(S.size());
    std::vector<double> alpha(m);
    if (m > 0) alpha[m - 1] = rho[m - 1] * dot(S[m - 1], q);
    for (int k = m - 1; k >= 0; --k) {
      const double a = alpha[k];
      const double* y = Y[k].data();
      if (k > 0) {
        const double* sn = S[k - 1].data();
        double next = 0;
        for (int j = 0; j < n; ++j) {
          q[j] -= a * y[j];
          next += sn[j] * q[j];
        }
        alpha[k - 1] = rho[k - 1] * next;
      } else {
        for (int j = 0; j < n; ++j) q[j] -= a * y[j];
      }
    }
    precondition(q);
    if (m > 0)
      for (int j = 0; j < n; ++j) q[j] *= gamma;
    double beta = m > 0 ? rho[0] * dot(Y[0], q) : 0.0;
    double slope = 0;
    for (int k = 0; k < m; ++k) {
      const double c = alpha[k] - beta;
      const double* sk = S[k].data();
      if (k + 1 < m) {
        const double* yn = Y[k + 1].data();
        double next = 0;
        for (int j = 0; j < n; ++j) {
          q[j] += c * sk[j];
          next += yn[j] * q[j];
        }
        beta = rho[k + 1] * next;
      } else {
        for (int j = 0; j < n; ++j) {
          q[j] += c * sk[j];
          d[j] = -q[j];
          slope += g[j] * d[j];
        }
      }
    }
    if (m == 0) {
      for (int j = 0; j < n; ++j) {
        d[j] = -q[j];
        slope += g[j] * d[j];
      }
    }
    if (!(slope < 0)) {  // not a descent direction: restart from the Lloyd step
      S.clear();
      Y.clear();
      rho.clear();
      q = g;
      precondition(q);
      for (int j = 0; j < n; ++j) d[j] = -q[j];
      slope = dot(g, d);
      if (!(slope < 0)) break;  // stationary
    }
    for (const int a : mv) base[a] = w.p[a];
    // Reconnection after every lbfgs_reconnect_every-th step and the last
    // (the regions stay a partition of the domain on any valid
    // triangulation in between; a vertex's moves since the last flips
    // are all tested then, its epoch kept).
    const int every = std::max(1, o.lbfgs_reconnect_every);
    const bool fixed_regions = !((it + 1) % every == 0 || it + 1 == o.iterations);
    double step = 1.0, f_new = f;
    bool accepted = false;
    // Boundary vertices land on the curve through their neighbours' positions
    // before the step (corners do not move).
    const auto before = [&](int v) -> const Point2& {
      return s.movable_flag_[v] ? base[v] : w.p[v];
    };
    for (int trial = 0; trial < 12; ++trial, step *= 0.5) {
      for (std::size_t k = 0; k < mv.size(); ++k) {
        const int a = mv[k];
        if (first[k + 1] - first[k] == 2)
          w.p[a] = {base[a][0] + step * d[first[k]], base[a][1] + step * d[first[k] + 1]};
        else
          w.p[a] = s.land(a, base[a],
                          {base[a][0] + step * d[first[k]] * s.dir_[a][0],
                           base[a][1] + step * d[first[k]] * s.dir_[a][1]},
                          before);
      }
      f_new = fixed_regions ? s.energy_if_valid<true>() : s.energy_if_valid<false>();
      if (std::isnan(f_new)) {
        ++r.rejected_moves;
        continue;
      }
      if (f_new <= f + 1e-4 * step * slope) {
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      // The line search failed (the energy is only piecewise smooth, and
      // reconnection changes it): take a Lloyd step and restart the memory.
      for (const int a : mv) w.p[a] = base[a];
      s.accumulate();
      lloyd_sweep(s, r);
      if (o.reconnect) s.reconnect();
      f = s.accumulate();
      gradient(g);
      S.clear();
      Y.clear();
      rho.clear();
      r.energy.push_back(f);
      r.seconds.push_back(since(start));
      continue;
    }
    r.moves += static_cast<long>(mv.size());
    // The line search holds the metric fixed (the energy whose gradient it
    // follows; comparing energies under the moved metric would favour
    // moving generators to where the metric is small, i.e. coarsening), and
    // so do the steps between reconnections: there the regions of the
    // accepted trial are the next iterate's. At a reconnection, the metric
    // at the new positions, the flips, and the regions again.
    if (!fixed_regions) {
      for (const int a : mv) s.refresh_metric(a);
      if (o.reconnect) s.reconnect();
      f_new = s.accumulate();
    }
    gradient(g_new);
    // The correction pairs' storage is recycled: two fresh vectors of n
    // doubles per iteration cost page faults at 10⁶ vertices.
    std::vector<double> sk = take_spare(), yk = take_spare();
    for (std::size_t k = 0; k < mv.size(); ++k) {
      const int a = mv[k];
      if (first[k + 1] - first[k] == 2) {
        sk[first[k]] = w.p[a][0] - base[a][0];
        sk[first[k] + 1] = w.p[a][1] - base[a][1];
      } else {
        sk[first[k]] =
            s.dir_[a][0] * (w.p[a][0] - base[a][0]) + s.dir_[a][1] * (w.p[a][1] - base[a][1]);
      }
    }
    for (int j = 0; j < n; ++j) yk[j] = g_new[j] - g[j];
    const double sy = dot(sk, yk);
    if (sy > 1e-300) {
      std::vector<double>& py = y_preconditioned;
      py = yk;
      precondition(py);
      const double ypy = dot(yk, py);
      if (ypy > 0) gamma = sy / ypy;
      S.push_back(std::move(sk));
      Y.push_back(std::move(yk));
      rho.push_back(1.0 / sy);
      if (static_cast<int>(S.size()) > o.lbfgs_memory) {
        spare.push_back(std::move(S.front()));
        spare.push_back(std::move(Y.front()));
        S.pop_front();
        Y.pop_front();
        rho.pop_front();
      }
    }
    g = g_new;
    f = f_new;
    r.energy.push_back(f);
    r.seconds.push_back(since(start));
  }
}

}  // namespace

AcvtReport optimize_acvt(Mesh& mesh, const MetricField& field, const AcvtOptions& o) {
  mesh.validate("ACVT input");
  const detail::BoundaryReference geometry(mesh);
  AcvtReport r = detail::optimize_acvt_unchecked(mesh, field, o, nullptr, &geometry);
  const auto check = mesh.check();
  COADAPT_VERIFY(check.ok, "ACVT produced an invalid mesh: ", check.message);
  return r;
}

AcvtReport detail::optimize_acvt_unchecked(Mesh& mesh, const MetricField& field,
                                           const AcvtOptions& o, VertexMetric* carried,
                                           const BoundaryReference* reference) {
  COADAPT_CHECK(o.iterations >= 0, "ACVT: iterations must be >= 0, got ", o.iterations);
  const auto start = Clock::now();
  WorkMesh w(mesh, field, carried);
  w.reference = reference;
  AcvtReport r;
  Acvt state(w, o);
  r.energy.push_back(state.accumulate());
  r.seconds.push_back(since(start));
  if (o.method == AcvtMethod::Lloyd)
    lloyd(state, o, r, start);
  else
    lbfgs(state, o, r, start);
  r.flips = w.stats.flips;
  mesh = w.to_mesh();
  if (carried) {
    // The field's metric (not the identity of the isotropic variant).
    *carried = w.live_metric();
    carried->metric = state.fm_;
  }
  return r;
}

}  // namespace coadapt
