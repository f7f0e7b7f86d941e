#include "coadapt/adapt/error_metric.hpp"

#include <algorithm>
#include <cmath>

#include "coadapt/common/error.hpp"

namespace coadapt {

ErrorNorm parse_error_norm(const std::string& name) {
  if (name == "L2") return ErrorNorm::L2;
  if (name == "H1") return ErrorNorm::H1;
  if (name == "Linf") return ErrorNorm::Linf;
  throw InputError(detail::concat("Adaptation/norm = '", name, "' is not one of L2, H1, Linf"));
}

Tensor2 metric_from_cubic(const CubicForm& t) {
  constexpr int n = 72;  // directions over [0, π)
  std::array<double, n> q{};
  int imax = 0;
  for (int i = 0; i < n; ++i) {
    const double th = M_PI * i / n, c = std::cos(th), s = std::sin(th);
    const double d =
        t[0] * c * c * c + 3 * t[1] * c * c * s + 3 * t[2] * c * s * s + t[3] * s * s * s;
    q[i] = std::pow(std::abs(d), 2.0 / 3.0);
    if (q[i] > q[imax]) imax = i;
  }
  const double th1 = M_PI * imax / n;
  const double l1 = q[imax];
  // Smallest λ₂ with λ₁cos² + λ₂sin² ≥ q in every sampled direction.
  double l2 = 0;
  for (int i = 0; i < n; ++i) {
    const double a = M_PI * i / n - th1;
    const double s2 = std::sin(a) * std::sin(a);
    if (s2 < 0.05) continue;
    l2 = std::max(l2, (q[i] - l1 * std::cos(a) * std::cos(a)) / s2);
  }
  l2 = std::min(std::max(l2, 0.0), l1);
  return from_eigen(l1, l2, th1);
}

std::vector<Tensor2> error_model(const MeshTopology& topo, const NodalField& u,
                                 HessianRecovery method, bool collective) {
  const int nv = topo.mesh().n_vertices();
  std::vector<Tensor2> Q(nv);
  std::vector<EigenDecomposition> ed(nv);
  if (u.degree == 1) {
    const auto H = recover_hessian(topo, u, method, collective);
    for (int v = 0; v < nv; ++v) {
      const auto e = eigen(H[v]);
      ed[v] = {std::abs(e.lambda1), std::abs(e.lambda2), e.theta};
    }
  } else {
    const auto T = recover_third_derivatives(topo, u);
    for (int v = 0; v < nv; ++v) ed[v] = eigen(metric_from_cubic(T[v]));
  }
  double lmax = 0;
  for (const auto& e : ed) {
    if (!std::isfinite(e.lambda1) || !std::isfinite(e.lambda2))
      throw NumericalError(
          "recovered derivatives are not finite (the discrete solution has NaN or Inf values)");
    lmax = std::max({lmax, e.lambda1, e.lambda2});
  }
  const double floor = lmax > 0 ? 1e-10 * lmax : 1.0;
  for (int v = 0; v < nv; ++v)
    Q[v] = from_eigen(std::max(ed[v].lambda1, floor), std::max(ed[v].lambda2, floor), ed[v].theta);
  return Q;
}

Metric lp_shape(const std::vector<Tensor2>& Q, int degree, ErrorNorm norm) {
  COADAPT_CHECK(degree == 1 || degree == 2, "error metric for degree ", degree);
  // The model error of order r in h (r = p + 1 for u, r = p for ∇u) is
  // |D| h^r with Q ∝ |D|^{2/(p+1)} (det Q ∝ |D|^{4/(p+1)}). In 2D, with the
  // vertex density d ∝ h⁻², minimising ∫ |D|^q d^{−rq/2} at fixed ∫ d gives
  // d ∝ |D|^{2q/(rq+2)}, so √det M = det(Q)^{1/2−α} with
  // α = ((r − p − 1) q + 2) / (2 (r q + 2)): 1/(2p + 4) for L², 0 for H¹
  // (the gradient error is graded like Q itself), 0 for L∞ (q → ∞).
  const int p = degree;
  const int r = norm == ErrorNorm::H1 ? p : p + 1;
  const double q = 2;
  const double alpha = norm == ErrorNorm::Linf ? 0.0 : ((r - p - 1) * q + 2) / (2 * (r * q + 2));
  const double exponent = -alpha;
  Metric m;
  m.tensors.resize(Q.size());
  for (std::size_t v = 0; v < Q.size(); ++v) m.tensors[v] = std::pow(Q[v].det(), exponent) * Q[v];
  return m;
}

double normalise_to_vertices(const Mesh& mesh, Metric& metric, double n_vertices, double h_min,
                             double h_max, double max_anisotropy) {
  COADAPT_CHECK(n_vertices > 0, "target vertex count ", n_vertices, " must be > 0");
  COADAPT_CHECK(h_min > 0 && h_min <= h_max, "h min = ", h_min, " and h max = ", h_max,
                ": need 0 < h min <= h max");
  const Metric shape = metric;
  double alpha = scale_for_vertices(complexity(mesh, shape), n_vertices);
  for (int it = 0; it < 8; ++it) {
    for (std::size_t v = 0; v < shape.tensors.size(); ++v)
      metric.tensors[v] = bound(alpha * shape.tensors[v], h_min, h_max, max_anisotropy);
    const double n = expected_vertices_with_boundary(mesh, metric);
    if (std::abs(n - n_vertices) < 0.002 * n_vertices) break;
    // Bounds at h_min or h_max make the count insensitive to α: stop when it no longer moves.
    const double next = alpha * n_vertices / n;
    if (!std::isfinite(next) || next <= 0) break;
    alpha = next;
  }
  return alpha;
}

double model_error_at_equal_complexity(const Mesh& mesh, const std::vector<Tensor2>& Q,
                                       const Metric& metric, int degree, ErrorNorm norm) {
  COADAPT_CHECK(Q.size() == metric.tensors.size() && Q.size() == mesh.points.size(),
                "model error: ", Q.size(), " error tensors and ", metric.tensors.size(),
                " metric tensors for ", mesh.points.size(), " vertices");
  const int p = degree;
  const int r = norm == ErrorNorm::H1 ? p : p + 1;
  std::vector<double> e2(Q.size());
  for (std::size_t v = 0; v < Q.size(); ++v) {
    const Tensor2& M = metric.tensors[v];
    const Tensor2 s = inverse(sqrt_tensor(M));
    // tr(S Q S) with S = M^{−1/2}.
    const Tensor2& q = Q[v];
    const double a11 = s.m11 * q.m11 + s.m12 * q.m12, a12 = s.m11 * q.m12 + s.m12 * q.m22;
    const double a21 = s.m12 * q.m11 + s.m22 * q.m12, a22 = s.m12 * q.m12 + s.m22 * q.m22;
    const double trace = a11 * s.m11 + a12 * s.m12 + a21 * s.m12 + a22 * s.m22;
    double e = std::pow(std::max(trace, 0.0), 0.5 * (p + 1));
    if (norm == ErrorNorm::H1) {
      const auto ev = eigen(M);
      e *= std::sqrt(std::max(ev.lambda1, ev.lambda2));
    }
    e2[v] = e * e;
  }
  double integral = 0;
  for (const auto& t : mesh.triangles)
    integral += signed_area(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]]) *
                (e2[t[0]] + e2[t[1]] + e2[t[2]]) / 3;
  return std::sqrt(std::max(integral, 0.0)) * std::pow(complexity(mesh, metric), 0.5 * r);
}

double ShapePrice::equal_error_time_ratio() const {
  const double s = std::clamp(solve_share, 0.0, 1.0);
  return std::pow(std::max(error_ratio, 0.0),
                  static_cast<double>(dimension) / std::max(1, rate_order)) *
         (1 - s + s * solve_ratio + std::max(0.0, added_work_share));
}

Tensor2 diffusion_shape(const std::array<double, 3>& K, double weight, double max_anisotropy) {
  const Tensor2 k{K[0], K[1], K[2]};
  if (!is_spd(k))
    throw InputError(detail::concat("diffusion tensor (", K[0], ", ", K[1], ", ", K[2],
                                    ") is not symmetric positive definite"));
  const auto e = eigen(k);
  // K⁻¹ has the large eigenvalue 1/λ₂ along v₂ (weak diffusion) and 1/λ₁ along
  // v₁ (strong diffusion): its unit elements are elongated along v₁.
  double ratio = std::sqrt(e.lambda1 / e.lambda2);  // size ratio of the K⁻¹ metric
  ratio = std::pow(ratio, std::clamp(weight, 0.0, 1.0));
  ratio = std::min(ratio, std::max(1.0, max_anisotropy));
  // Unit determinant: sizes √ratio along v₁ and 1/√ratio along v₂.
  const double s = std::sqrt(ratio);
  return from_sizes(s, 1.0 / s, e.theta);
}

int intersect_diffusion_alignment(const Mesh& mesh, Metric& metric, const Problem& problem,
                                  double weight, double max_anisotropy) {
  int n = 0;
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    const auto K = problem.diffusion(mesh.points[v]);
    const Tensor2 shape = diffusion_shape(K, weight, max_anisotropy);
    if (shape.m11 == shape.m22 && shape.m12 == 0) continue;
    ++n;
    const double density = std::sqrt(metric.tensors[v].det());
    metric.tensors[v] = intersect(metric.tensors[v], density * shape);
  }
  return n;
}

}  // namespace coadapt
