#include "coadapt/adapt/error_metric3.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coadapt/common/error.hpp"

namespace coadapt {

namespace {

double tet_volume(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  const Point3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const Point3 v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const Point3 w{d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
          u[2] * (v[0] * w[1] - v[1] * w[0])) /
         6;
}

// tr(S Q S) with S = M^{−1/2}: Q's size in the unit ball of M.
double trace_in_metric(const Tensor3& M, const Tensor3& Q) {
  const EigenDecomposition3 e = eigen3(M);
  double t = 0;
  for (int i = 0; i < 3; ++i) t += Q.quad(e.vectors[i]) / e.lambda[i];
  return t;
}

// The six edges of a tetrahedron as local vertex pairs.
constexpr int kEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};

}  // namespace

std::vector<Tensor3> error_model3(const std::vector<Tensor3>& hessian) {
  std::vector<EigenDecomposition3> e(hessian.size());
  double largest = 0;
  for (std::size_t v = 0; v < hessian.size(); ++v) {
    e[v] = eigen3(hessian[v]);
    for (const double l : e[v].lambda) largest = std::max(largest, std::abs(l));
  }
  const double floor = std::max(1e-10 * largest, 1e-300);
  std::vector<Tensor3> q(hessian.size());
  for (std::size_t v = 0; v < hessian.size(); ++v) {
    std::array<double, 3> l{};
    for (int i = 0; i < 3; ++i) l[i] = std::max(std::abs(e[v].lambda[i]), floor);
    q[v] = from_eigen3(l, e[v].vectors);
  }
  return q;
}

double lq_exponent3(ErrorNorm norm) {
  if (norm != ErrorNorm::L2) return 0;
  const double p = 1, r = p + 1, q = 2;
  return ((r - p - 1) * q + 2) / (2 * (r * q + 3));
}

Metric3 lp_shape3(const std::vector<Tensor3>& Q, ErrorNorm norm) {
  Metric3 m;
  m.tensors.resize(Q.size());
  const double alpha = lq_exponent3(norm);
  for (std::size_t v = 0; v < Q.size(); ++v) m.tensors[v] = std::pow(Q[v].det(), -alpha) * Q[v];
  return m;
}

void normalise_to_vertices3(const VolumeMesh& mesh, Metric3& m, double n_vertices, double h_min,
                            double h_max, double max_anisotropy) {
  const Metric3 shape = m;
  double alpha = 1;
  for (int it = 0; it < 6; ++it) {
    for (std::size_t v = 0; v < m.tensors.size(); ++v)
      m.tensors[v] = bound(alpha * shape.tensors[v], h_min, h_max, max_anisotropy);
    const double n = expected_vertices3(complexity(mesh, m));
    if (std::abs(n / n_vertices - 1) < 0.01) break;
    alpha *= std::pow(n_vertices / n, 2.0 / 3.0);
  }
}

double model_error_at_equal_complexity3(const VolumeMesh& mesh, const std::vector<Tensor3>& Q,
                                        const Metric3& metric, ErrorNorm norm) {
  COADAPT_CHECK(Q.size() == metric.tensors.size() && Q.size() == mesh.points.size(),
                "model error: ", Q.size(), " error tensors and ", metric.tensors.size(),
                " metric tensors for ", mesh.points.size(), " vertices");
  const double r = norm == ErrorNorm::H1 ? 1 : 2;
  std::vector<double> e2(Q.size());
  for (std::size_t v = 0; v < Q.size(); ++v) {
    double e = std::max(trace_in_metric(metric.tensors[v], Q[v]), 0.0);  // P1: power (p+1)/2 = 1
    if (norm == ErrorNorm::H1) e *= std::sqrt(eigen3(metric.tensors[v]).lambda[0]);
    e2[v] = e * e;
  }
  double integral = 0;
  for (const auto& t : mesh.tetrahedra)
    integral +=
        tet_volume(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]], mesh.points[t[3]]) *
        (e2[t[0]] + e2[t[1]] + e2[t[2]] + e2[t[3]]) / 4;
  return std::sqrt(std::max(integral, 0.0)) * std::pow(complexity(mesh, metric), r / 3);
}

ErrorEstimate interpolation_estimate3(const VolumeMesh& mesh, const std::vector<Tensor3>& Q) {
  COADAPT_CHECK(static_cast<int>(Q.size()) == mesh.n_vertices(), "error model has ", Q.size(),
                " tensors for ", mesh.n_vertices(), " vertices");
  // ∫_T λ^α = 6|T| α! / (|α| + 3)! for |α| = 4: 6|T|/5040 times 4 for the
  // same edge twice (λᵢ²λⱼ²), 2 for two edges sharing a vertex (λᵢ²λⱼλₖ),
  // 1 for two opposite edges (λᵢλⱼλₖλₗ).
  ErrorEstimate est;
  est.cell_squared.resize(mesh.n_tetrahedra());
  double total = 0;
  for (int t = 0; t < mesh.n_tetrahedra(); ++t) {
    const auto& tet = mesh.tetrahedra[t];
    const Tensor3 q = 0.25 * (Q[tet[0]] + Q[tet[1]] + Q[tet[2]] + Q[tet[3]]);
    double c[6];
    for (int e = 0; e < 6; ++e) {
      const Point3& a = mesh.points[tet[kEdges[e][0]]];
      const Point3& b = mesh.points[tet[kEdges[e][1]]];
      c[e] = q.quad({b[0] - a[0], b[1] - a[1], b[2] - a[2]});
    }
    double s = 0;
    for (int e = 0; e < 6; ++e)
      for (int f = 0; f < 6; ++f) {
        const int shared = (kEdges[e][0] == kEdges[f][0]) + (kEdges[e][0] == kEdges[f][1]) +
                           (kEdges[e][1] == kEdges[f][0]) + (kEdges[e][1] == kEdges[f][1]);
        s += c[e] * c[f] * (shared == 2 ? 4.0 : shared == 1 ? 2.0 : 1.0);
      }
    const double volume = tet_volume(mesh.points[tet[0]], mesh.points[tet[1]], mesh.points[tet[2]],
                                     mesh.points[tet[3]]);
    est.cell_squared[t] = 0.25 * 6 * volume * s / 5040;
    total += est.cell_squared[t];
  }
  est.total = std::sqrt(std::max(total, 0.0));
  return est;
}

Tensor3 diffusion_shape3(const std::array<double, 6>& K, double weight, double max_anisotropy) {
  const Tensor3 k{K[0], K[1], K[2], K[3], K[4], K[5]};
  if (!is_spd(k))
    throw InputError(detail::concat("diffusion tensor (", K[0], ", ", K[1], ", ", K[2], ", ", K[3],
                                    ", ", K[4], ", ", K[5],
                                    ") is not symmetric positive definite"));
  const EigenDecomposition3 e = eigen3(k);
  // K⁻¹'s unit elements have sizes √λᵢ(K) along K's eigenvectors (long
  // where the diffusion is strong); weighted by w and with their ratio
  // capped, then scaled to unit determinant.
  const double w = std::clamp(weight, 0.0, 1.0);
  std::array<double, 3> h{};
  for (int i = 0; i < 3; ++i) h[i] = std::pow(e.lambda[i] / e.lambda[2], 0.5 * w);
  const double cap = std::max(1.0, max_anisotropy);
  for (int i = 0; i < 2; ++i) h[i] = std::min(h[i], cap);  // h[2] = 1 is the smallest
  const double scale = std::cbrt(h[0] * h[1] * h[2]);
  for (double& x : h) x /= scale;
  return from_sizes3(h, e.vectors);
}

int intersect_diffusion_alignment3(const VolumeMesh& mesh, Metric3& metric, const Problem& problem,
                                   double weight, double max_anisotropy) {
  int n = 0;
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    const Tensor3 shape =
        diffusion_shape3(problem.diffusion(mesh.points[v]), weight, max_anisotropy);
    const EigenDecomposition3 e = eigen3(shape);
    if (e.lambda[0] <= e.lambda[2] * (1 + 1e-12)) continue;
    ++n;
    // The shape at the metric's density: det(ρ S) = det M with det S = 1.
    const double density = std::cbrt(metric.tensors[v].det());
    metric.tensors[v] = intersect(metric.tensors[v], density * shape);
  }
  return n;
}

double tet_anisotropy(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  // J = E_T E_R⁻¹ with E the edge matrices (columns b−a, c−a, d−a) of T
  // and of the regular tetrahedron R; its singular values are √eig(J Jᵀ).
  // E_R⁻¹ of R = (0,0,0), (1,0,0), (½,√3/2,0), (½,√3/6,√(2/3)).
  const double s3 = std::sqrt(3.0), s23 = std::sqrt(2.0 / 3.0);
  const double R[3][3] = {{1, 0.5, 0.5}, {0, s3 / 2, s3 / 6}, {0, 0, s23}};
  // Upper triangular inverse.
  double Ri[3][3] = {};
  Ri[0][0] = 1 / R[0][0];
  Ri[1][1] = 1 / R[1][1];
  Ri[2][2] = 1 / R[2][2];
  Ri[0][1] = -R[0][1] * Ri[1][1] / R[0][0];
  Ri[1][2] = -R[1][2] * Ri[2][2] / R[1][1];
  Ri[0][2] = -(R[0][1] * Ri[1][2] + R[0][2] * Ri[2][2]) / R[0][0];
  const Point3 cols[3] = {{b[0] - a[0], b[1] - a[1], b[2] - a[2]},
                          {c[0] - a[0], c[1] - a[1], c[2] - a[2]},
                          {d[0] - a[0], d[1] - a[1], d[2] - a[2]}};
  double J[3][3] = {};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) J[i][j] += cols[k][i] * Ri[k][j];
  double G[3][3] = {};  // J Jᵀ
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) G[i][j] += J[i][k] * J[j][k];
  const EigenDecomposition3 e = eigen3({G[0][0], G[0][1], G[0][2], G[1][1], G[1][2], G[2][2]});
  if (!(e.lambda[2] > 0)) return std::numeric_limits<double>::infinity();
  return std::sqrt(e.lambda[0] / e.lambda[2]);
}

double max_tet_anisotropy(const VolumeMesh& mesh) { return tet_anisotropy_stats(mesh).max; }

TetAnisotropy tet_anisotropy_stats(const VolumeMesh& mesh) {
  std::vector<double> a(mesh.tetrahedra.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto& t = mesh.tetrahedra[i];
    a[i] =
        tet_anisotropy(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]], mesh.points[t[3]]);
  }
  TetAnisotropy s;
  if (a.empty()) return s;
  s.max = std::max(1.0, *std::max_element(a.begin(), a.end()));
  const auto k = a.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(a.size() - 1));
  std::nth_element(a.begin(), k, a.end());
  s.p99 = std::max(1.0, *k);
  return s;
}

double diffusion_anisotropy3(const Problem& problem, const VolumeMesh& mesh) {
  double a = 1;
  for (const auto& p : mesh.points) {
    const auto K = problem.diffusion(p);
    const EigenDecomposition3 e = eigen3({K[0], K[1], K[2], K[3], K[4], K[5]});
    if (e.lambda[2] > 0) a = std::max(a, e.lambda[0] / e.lambda[2]);
  }
  return a;
}

}  // namespace coadapt
