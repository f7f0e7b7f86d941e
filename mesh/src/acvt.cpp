// Anisotropic centroidal Voronoi tessellation (Du & Wang) on a triangulation.
//
// The Voronoi region V_i of each generator is approximated on the current
// triangulation by its barycentric dual: in triangle K the region of vertex i
// is the quadrilateral (z_i, m_ij, g_K, m_ik). The construction is affine
// invariant, so in a constant metric it is the dual of the metric-space
// triangulation, whose Voronoi regions it approximates for near-equilateral
// (unit) triangles. M is linear on K; a 5-point rule per region is exact for
// the quadratic integrands of A_i = ∫ρM, b_i = ∫ρMx and E. Lloyd moves z_i to
// A_i⁻¹b_i (on its segment line for boundary generators); the accelerated
// variant is L-BFGS on E with g_i = 2(A_i z_i − b_i), preconditioned by the
// Lloyd block-diagonal (2A_i)⁻¹, so that its first step is the Lloyd step.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>

#include "coadapt/mesh/error.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "work_mesh.hpp"

namespace coadapt {

namespace {

using detail::WorkMesh;
using Clock = std::chrono::steady_clock;

/// The optimisation state: the field metric at the vertices, the movable vertices.
class Acvt {
public:
  Acvt(WorkMesh& w, const AcvtOptions& o) : w_(w), o_(o), fm_(w.m) {
    classify();
    if (o_.isotropic)
      for (auto& m : w_.m) m = Tensor2{};  // Euclidean Delaunay reconnection
  }

  /// A_i = ∫_{V_i} ρM, b_i = ∫_{V_i} ρMx and E over the Voronoi regions
  /// approximated on the current triangulation by its barycentric dual: the
  /// region of vertex i in K is the quadrilateral (z_i, m_ij, g, m_ik) (affine
  /// invariant, so in a constant metric it is the metric-space dual), with M
  /// linear on K and a 5-point rule exact for quadratics.
  double accumulate() {
    const int n = w_.n_vertex_slots();
    A_.assign(n, Tensor2{0, 0, 0});
    b_.assign(n, {0, 0});
    double e = 0;
    Point2 poly[8], tmp[8];
    for (int t = 0; t < w_.n_triangle_slots(); ++t) {
      if (!w_.alive(t)) continue;
      const auto& x = w_.v[t];
      Tensor2 M = (1.0 / 3) * (fm_[x[0]] + fm_[x[1]] + fm_[x[2]]);
      double rho = 1;
      if (o_.isotropic) {
        rho = M.det();
        M = Tensor2{};
      }
      for (int i = 0; i < 3; ++i) {
        const int a = x[i];
        const Point2& z = w_.p[a];
        int np = 3;
        for (int k = 0; k < 3; ++k) poly[k] = w_.p[x[(i + k) % 3]];
        // Clip K by the metric bisectors with the two other vertices:
        // keep {y : 2 (z_j − z)ᵀ M y ≤ z_jᵀ M z_j − zᵀ M z}.
        for (int k = 1; k < 3 && np > 0; ++k) {
          const Point2& zj = w_.p[x[(i + k) % 3]];
          const double dx = zj[0] - z[0], dy = zj[1] - z[1];
          const double nx = 2 * (M.m11 * dx + M.m12 * dy), ny = 2 * (M.m12 * dx + M.m22 * dy);
          const double rhs = M.quad(zj[0], zj[1]) - M.quad(z[0], z[1]);
          int nt = 0;
          for (int q = 0; q < np; ++q) {
            const Point2& P = poly[q];
            const Point2& Q = poly[(q + 1) % np];
            const double fp = nx * P[0] + ny * P[1] - rhs, fq = nx * Q[0] + ny * Q[1] - rhs;
            if (fp <= 0) tmp[nt++] = P;
            if ((fp < 0) != (fq < 0) && fp != fq) {
              const double s = fp / (fp - fq);
              if (s > 0 && s < 1) tmp[nt++] = {P[0] + s * (Q[0] - P[0]), P[1] + s * (Q[1] - P[1])};
            }
          }
          np = nt;
          for (int q = 0; q < np; ++q) poly[q] = tmp[q];
        }
        // Area, first and second moments of the convex polygon (fan from poly[0]).
        double area = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
        for (int q = 1; q + 1 < np; ++q) {
          const Point2 &p0 = poly[0], &p1 = poly[q], &p2 = poly[q + 1];
          const double ar = signed_area(p0, p1, p2);
          const double cx = p0[0] + p1[0] + p2[0], cy = p0[1] + p1[1] + p2[1];
          area += ar;
          sx += ar * cx / 3;
          sy += ar * cy / 3;
          sxx += ar / 12 * (p0[0] * p0[0] + p1[0] * p1[0] + p2[0] * p2[0] + cx * cx);
          sxy += ar / 12 * (p0[0] * p0[1] + p1[0] * p1[1] + p2[0] * p2[1] + cx * cy);
          syy += ar / 12 * (p0[1] * p0[1] + p1[1] * p1[1] + p2[1] * p2[1] + cy * cy);
        }
        if (!(area > 0)) continue;
        // ∫ (y − z)ᵀ M (y − z) = M : (∫yyᵀ − z Sᵀ − S zᵀ + area z zᵀ).
        const double cxx = sxx - 2 * z[0] * sx + area * z[0] * z[0];
        const double cxy = sxy - z[0] * sy - z[1] * sx + area * z[0] * z[1];
        const double cyy = syy - 2 * z[1] * sy + area * z[1] * z[1];
        e += rho * (M.m11 * cxx + 2 * M.m12 * cxy + M.m22 * cyy);
        A_[a] = A_[a] + (rho * area) * M;
        b_[a][0] += rho * (M.m11 * sx + M.m12 * sy);
        b_[a][1] += rho * (M.m12 * sx + M.m22 * sy);
      }
    }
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

  void refresh_metric(int a) {
    fm_[a] = w_.metric_at(w_.p[a], a);
    w_.m[a] = o_.isotropic ? Tensor2{} : fm_[a];
  }

  /// Metric Delaunay flips (Euclidean in the isotropic case), then the graph.
  long reconnect() { return w_.flip_sweeps(8); }

  /// All triangles positively oriented (exact)?
  bool all_valid() const {
    for (int t = 0; t < w_.n_triangle_slots(); ++t) {
      if (!w_.alive(t)) continue;
      const auto& x = w_.v[t];
      if (orient2d(w_.p[x[0]], w_.p[x[1]], w_.p[x[2]]) <= 0) return false;
    }
    return true;
  }

  WorkMesh& w_;
  const AcvtOptions& o_;
  std::vector<Tensor2> fm_;                     ///< the field's metric at the vertices
  std::vector<Tensor2> A_;
  std::vector<std::array<double, 2>> b_;
  std::vector<int> movable_;                    ///< vertices that move
  std::vector<std::array<double, 2>> dir_;      ///< segment direction of boundary vertices
  std::vector<int> ball_;

private:
private:
  void classify() {
    dir_.assign(w_.n_vertex_slots(), {0, 0});
    for (int a = 0; a < w_.n_vertex_slots(); ++a) {
      if (w_.vdead[a] || w_.kind[a] == VertexKind::Corner) continue;
      if (w_.kind[a] == VertexKind::Boundary) {
        // Direction of its segment, from the two neighbours on it.
        int e1, e2;
        if (!w_.segment_neighbours(a, e1, e2)) continue;  // cannot tell the segment: keep it fixed
        double dx = w_.p[e2][0] - w_.p[e1][0], dy = w_.p[e2][1] - w_.p[e1][1];
        const double l = std::hypot(dx, dy);
        dir_[a] = {dx / l, dy / l};
      }
      movable_.push_back(a);
    }
  }

};

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// One Gauss–Seidel Lloyd sweep: every movable generator towards the centroid
/// of its region (halving the step while it would invert a triangle).
void lloyd_sweep(Acvt& s, AcvtReport& r) {
  for (const int a : s.movable_) {
    Point2 c;
    if (!s.centroid(a, c)) continue;
    const Point2 z = s.w_.p[a];
    bool moved = false;
    for (const double alpha : {1.0, 0.5, 0.25}) {
      if (s.try_move(a, {z[0] + alpha * (c[0] - z[0]), z[1] + alpha * (c[1] - z[1])})) {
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
void lbfgs(Acvt& s, const AcvtOptions& o, AcvtReport& r, Clock::time_point start) {
  auto& w = s.w_;
  const auto& mv = s.movable_;
  // Coordinates: 2 per interior vertex, 1 (along the segment) per boundary vertex.
  std::vector<int> first(mv.size() + 1, 0);
  for (std::size_t k = 0; k < mv.size(); ++k)
    first[k + 1] = first[k] + (w.kind[mv[k]] == VertexKind::Interior ? 2 : 1);
  const int n = first.back();
  auto gradient = [&](std::vector<double>& g) {
    g.assign(n, 0.0);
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
  std::deque<double> rho;
  std::vector<double> g, g_new, d(n), q;
  double f = r.energy.back();
  gradient(g);
  std::vector<Point2> base(w.n_vertex_slots());
  for (int it = 0; it < o.iterations; ++it) {
    // Two-loop recursion.
    q = g;
    std::vector<double> alpha(S.size());
    for (int k = static_cast<int>(S.size()) - 1; k >= 0; --k) {
      alpha[k] = rho[k] * dot(S[k], q);
      for (int j = 0; j < n; ++j) q[j] -= alpha[k] * Y[k][j];
    }
    precondition(q);
    for (std::size_t k = 0; k < S.size(); ++k) {
      const double beta = rho[k] * dot(Y[k], q);
      for (int j = 0; j < n; ++j) q[j] += (alpha[k] - beta) * S[k][j];
    }
    for (int j = 0; j < n; ++j) d[j] = -q[j];
    double slope = dot(g, d);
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
    double step = 1.0, f_new = f;
    bool accepted = false;
    for (int trial = 0; trial < 12; ++trial, step *= 0.5) {
      for (std::size_t k = 0; k < mv.size(); ++k) {
        const int a = mv[k];
        if (first[k + 1] - first[k] == 2)
          w.p[a] = {base[a][0] + step * d[first[k]], base[a][1] + step * d[first[k] + 1]};
        else
          w.p[a] = {base[a][0] + step * d[first[k]] * s.dir_[a][0], base[a][1] + step * d[first[k]] * s.dir_[a][1]};
      }
      if (!s.all_valid()) {
        ++r.rejected_moves;
        continue;
      }
      f_new = s.accumulate();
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
    for (const int a : mv) s.refresh_metric(a);
    if (o.reconnect) s.reconnect();
    f_new = s.accumulate();
    gradient(g_new);
    std::vector<double> sk(n), yk(n);
    for (std::size_t k = 0; k < mv.size(); ++k) {
      const int a = mv[k];
      if (first[k + 1] - first[k] == 2) {
        sk[first[k]] = w.p[a][0] - base[a][0];
        sk[first[k] + 1] = w.p[a][1] - base[a][1];
      } else {
        sk[first[k]] = s.dir_[a][0] * (w.p[a][0] - base[a][0]) + s.dir_[a][1] * (w.p[a][1] - base[a][1]);
      }
    }
    for (int j = 0; j < n; ++j) yk[j] = g_new[j] - g[j];
    const double sy = dot(sk, yk);
    if (sy > 1e-300) {
      S.push_back(std::move(sk));
      Y.push_back(std::move(yk));
      rho.push_back(1.0 / sy);
      if (static_cast<int>(S.size()) > o.lbfgs_memory) {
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
  AcvtReport r = detail::optimize_acvt_unchecked(mesh, field, o);
  const auto check = mesh.check();
  COADAPT_VERIFY(check.ok, "ACVT produced an invalid mesh: ", check.message);
  return r;
}

AcvtReport detail::optimize_acvt_unchecked(Mesh& mesh, const MetricField& field, const AcvtOptions& o) {
  COADAPT_CHECK(o.iterations >= 0, "ACVT: iterations must be >= 0, got ", o.iterations);
  const auto start = Clock::now();
  WorkMesh w(mesh, field);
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
  return r;
}

}  // namespace coadapt
