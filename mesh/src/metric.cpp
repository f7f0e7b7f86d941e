#include "coadapt/mesh/metric.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "coadapt/common/error.hpp"
#include "metric_detail.hpp"

namespace coadapt {

namespace {

/// det = a c − b² without cancellation (Kahan's fma trick): anisotropy 1e6
/// means eigenvalue ratios 1e12, where the naive determinant loses all digits.
double accurate_det(double a, double b, double c) {
  const double w = b * b;
  const double e = std::fma(-b, b, w);  // the rounding error of b*b
  const double f = std::fma(a, c, -w);
  return f + e;
}

std::string str(const Tensor2& m) {
  return detail::concat("(", m.m11, ", ", m.m12, ", ", m.m22, ")");
}

template <typename F>
Tensor2 apply(const Tensor2& m, F f) {
  const auto e = eigen(m);
  return from_eigen(f(e.lambda1), f(e.lambda2), e.theta);
}

}  // namespace

EigenDecomposition eigen(const Tensor2& m) {
  EigenDecomposition e;
  const double mean = 0.5 * (m.m11 + m.m22);
  const double half_diff = 0.5 * (m.m11 - m.m22);
  const double r = std::hypot(half_diff, m.m12);
  e.lambda1 = mean + r;
  // λ₂ = det / λ₁ keeps its relative accuracy when λ₂ ≪ λ₁ (mean − r would not).
  const double det = accurate_det(m.m11, m.m12, m.m22);
  e.lambda2 = e.lambda1 != 0 ? det / e.lambda1 : mean - r;
  if (mean < 0) e.lambda2 = mean - r;  // not SPD: the plain formula is as good
  e.theta = 0.5 * std::atan2(2 * m.m12, m.m11 - m.m22);
  return e;
}

Tensor2 from_eigen(double l1, double l2, double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  return {l1 * c * c + l2 * s * s, (l1 - l2) * c * s, l1 * s * s + l2 * c * c};
}

Tensor2 from_sizes(double h1, double h2, double theta) {
  return from_eigen(1 / (h1 * h1), 1 / (h2 * h2), theta);
}

bool is_spd(const Tensor2& m) {
  if (!std::isfinite(m.m11) || !std::isfinite(m.m12) || !std::isfinite(m.m22)) return false;
  return m.m11 > 0 && m.m22 > 0 && accurate_det(m.m11, m.m12, m.m22) > 0;
}

Tensor2 log_tensor(const Tensor2& m) {
  return apply(m, [](double l) { return std::log(l); });
}
Tensor2 exp_tensor(const Tensor2& m) {
  return apply(m, [](double l) { return std::exp(l); });
}
Tensor2 sqrt_tensor(const Tensor2& m) {
  return apply(m, [](double l) { return std::sqrt(l); });
}
Tensor2 inverse(const Tensor2& m) {
  const double d = accurate_det(m.m11, m.m12, m.m22);
  return {m.m22 / d, -m.m12 / d, m.m11 / d};
}

Tensor2 interpolate(const std::vector<double>& weights, const std::vector<Tensor2>& tensors) {
  COADAPT_ASSERT(weights.size() == tensors.size());
  Tensor2 sum{0, 0, 0};
  for (std::size_t i = 0; i < tensors.size(); ++i) sum = sum + weights[i] * log_tensor(tensors[i]);
  return exp_tensor(sum);
}

Tensor2 interpolate(const Tensor2& a, const Tensor2& b, double t) {
  return exp_tensor((1 - t) * log_tensor(a) + t * log_tensor(b));
}

Tensor2 intersect(const Tensor2& a, const Tensor2& b) {
  // Simultaneous reduction in the form C = A^{-1/2} B A^{-1/2} = Q diag(μ) Qᵀ,
  // A ∩ B = A^{1/2} Q diag(max(1, μ)) Qᵀ A^{1/2}: symmetric at every step.
  const Tensor2 s = sqrt_tensor(a);
  const Tensor2 si = inverse(s);
  auto mul = [](const Tensor2& x, const Tensor2& y) {  // x y x for symmetric x, y
    const double p11 = x.m11 * y.m11 + x.m12 * y.m12, p12 = x.m11 * y.m12 + x.m12 * y.m22;
    const double p21 = x.m12 * y.m11 + x.m22 * y.m12, p22 = x.m12 * y.m12 + x.m22 * y.m22;
    return Tensor2{p11 * x.m11 + p12 * x.m12, p11 * x.m12 + p12 * x.m22, p21 * x.m12 + p22 * x.m22};
  };
  const Tensor2 c = mul(si, b);
  const auto e = eigen(c);
  const Tensor2 d = from_eigen(std::max(1.0, e.lambda1), std::max(1.0, e.lambda2), e.theta);
  return mul(s, d);
}

Tensor2 bound(const Tensor2& m, double h_min, double h_max, double max_anisotropy) {
  const auto e = eigen(m);
  double h1 = 1 / std::sqrt(e.lambda1), h2 = 1 / std::sqrt(e.lambda2);  // h1 ≤ h2
  h1 = std::clamp(h1, h_min, h_max);
  h2 = std::clamp(h2, h_min, h_max);
  // Keep the fine size (accuracy) and shrink the coarse one.
  h2 = std::min(h2, max_anisotropy * h1);
  return from_eigen(1 / (h1 * h1), 1 / (h2 * h2), e.theta);
}

double edge_length(const Point2& p, const Point2& q, const Tensor2& mp, const Tensor2& mq) {
  const double ex = q[0] - p[0], ey = q[1] - p[1];
  const double lp = std::sqrt(std::max(0.0, mp.quad(ex, ey)));
  const double lq = std::sqrt(std::max(0.0, mq.quad(ex, ey)));
  return detail::logarithmic_mean(lp, lq);
}

double metric_quality(const Point2& a, const Point2& b, const Point2& c, const Tensor2& ma,
                      const Tensor2& mb, const Tensor2& mc) {
  // The quality of the mean metric; it is invariant under scaling the
  // metric, so the sum will do.
  const Tensor2 m{ma.m11 + mb.m11 + mc.m11, ma.m12 + mb.m12 + mc.m12, ma.m22 + mb.m22 + mc.m22};
  const double s = m.quad(b[0] - a[0], b[1] - a[1]) + m.quad(c[0] - b[0], c[1] - b[1]) +
                   m.quad(a[0] - c[0], a[1] - c[1]);
  if (!(s > 0)) return 0;
  return 4 * std::sqrt(3.0) * signed_area(a, b, c) * std::sqrt(std::max(0.0, m.det())) / s;
}

void Metric::validate(const std::string& what) const {
  for (int v = 0; v < n_vertices(); ++v) {
    const Tensor2& m = tensors[v];
    COADAPT_CHECK(std::isfinite(m.m11) && std::isfinite(m.m12) && std::isfinite(m.m22), what,
                  ": vertex ", v + 1, ": tensor ", str(m), " is not finite");
    COADAPT_CHECK(is_spd(m), what, ": vertex ", v + 1, ": tensor ", str(m),
                  " is not symmetric positive definite (det ", accurate_det(m.m11, m.m12, m.m22),
                  ")");
  }
}

Metric metric_from_sizes(const std::vector<double>& h) {
  Metric m;
  m.tensors.resize(h.size());
  for (std::size_t v = 0; v < h.size(); ++v) {
    COADAPT_CHECK(std::isfinite(h[v]) && h[v] > 0, "size field: vertex ", v + 1, ": size ", h[v],
                  " must be positive and finite");
    m.tensors[v] = isotropic(h[v]);
  }
  return m;
}

void bound(Metric& metric, double h_min, double h_max, double max_anisotropy) {
  COADAPT_CHECK(h_min > 0 && h_min <= h_max,
                "metric bounds: need 0 < h_min <= h_max, got h_min = ", h_min, ", h_max = ", h_max);
  COADAPT_CHECK(max_anisotropy >= 1, "metric bounds: max anisotropy ", max_anisotropy,
                " must be >= 1");
  for (auto& t : metric.tensors) t = bound(t, h_min, h_max, max_anisotropy);
}

double complexity(const Mesh& mesh, const Metric& metric) {
  COADAPT_CHECK(metric.n_vertices() == mesh.n_vertices(), "metric has ", metric.n_vertices(),
                " tensors for ", mesh.n_vertices(), " vertices");
  double c = 0;
  for (const auto& t : mesh.triangles) {
    const double a = signed_area(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]]);
    double s = 0;
    for (const int v : t) s += std::sqrt(std::max(0.0, metric.tensors[v].det()));
    c += a * s / 3;
  }
  return c;
}

double boundary_length(const Mesh& mesh, const Metric& metric) {
  COADAPT_CHECK(metric.n_vertices() == mesh.n_vertices(), "metric has ", metric.n_vertices(),
                " tensors for ", mesh.n_vertices(), " vertices");
  // Edges of one triangle: each (min, max) once after sorting the 3T edges.
  std::vector<std::array<int, 2>> e;
  e.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    for (int i = 0; i < 3; ++i)
      e.push_back({std::min(t[i], t[(i + 1) % 3]), std::max(t[i], t[(i + 1) % 3])});
  std::sort(e.begin(), e.end());
  double l = 0;
  for (std::size_t k = 0; k < e.size();) {
    std::size_t j = k + 1;
    while (j < e.size() && e[j] == e[k]) ++j;
    if (j - k == 1)
      l += edge_length(mesh.points[e[k][0]], mesh.points[e[k][1]], metric.tensors[e[k][0]],
                       metric.tensors[e[k][1]]);
    k = j;
  }
  return l;
}

double expected_vertices_with_boundary(const Mesh& mesh, const Metric& metric) {
  return expected_vertices(complexity(mesh, metric)) + 0.5 * boundary_length(mesh, metric);
}

double scale_for_vertices(double complexity, double n_vertices) {
  COADAPT_CHECK(complexity > 0 && std::isfinite(complexity), "metric complexity ", complexity,
                " must be positive and finite");
  COADAPT_CHECK(n_vertices > 0 && std::isfinite(n_vertices), "target vertex count ", n_vertices,
                " must be positive");
  return std::sqrt(3.0) * n_vertices / (2 * complexity);
}

int gradate(const Mesh& mesh, Metric& metric, double beta, int max_sweeps) {
  COADAPT_CHECK(beta > 1 && std::isfinite(beta), "gradation ", beta, " must be > 1");
  COADAPT_CHECK(metric.n_vertices() == mesh.n_vertices(), "metric has ", metric.n_vertices(),
                " tensors for ", mesh.n_vertices(), " vertices");
  const auto edges = unique_edges(mesh);
  const double lnb = std::log(beta);
  auto& m = metric.tensors;
  // Grows the metric of `from` along the edge and intersects it into `to`.
  auto spread = [&](int from, int to) {
    const auto& p = mesh.points[from];
    const auto& q = mesh.points[to];
    const double l = std::sqrt(m[from].quad(q[0] - p[0], q[1] - p[1]));
    const double eta = 1.0 / ((1 + l * lnb) * (1 + l * lnb));
    const Tensor2 grown = eta * m[from];
    // Only intersect when the grown metric asks for more somewhere (cheap test
    // first: both eigenvalues of grown relative to m[to] ≤ 1 means no change).
    const Tensor2 r = intersect(m[to], grown);
    const double change =
        std::abs(r.m11 - m[to].m11) + std::abs(r.m12 - m[to].m12) + std::abs(r.m22 - m[to].m22);
    if (change <= 1e-6 * m[to].trace()) return false;
    m[to] = r;
    return true;
  };
  return detail::sweep_to_fixed_point(edges, spread, max_sweeps);
}

Tensor2 AnalyticMetric::at(const Point2& p, int&) const {
  Tensor2 t = f_(p);
  t = scale_ * t;
  COADAPT_CHECK(is_spd(t), "metric at (", p[0], ", ", p[1], "): tensor ", str(t),
                " is not symmetric positive definite and finite");
  return t;
}

BackgroundMetric::BackgroundMetric(const Mesh& mesh, const Metric& metric)
    : locator_(mesh), metric_(metric) {
  COADAPT_CHECK(metric.n_vertices() == mesh.n_vertices(), "background metric has ",
                metric.n_vertices(), " tensors for ", mesh.n_vertices(), " vertices");
  metric_.validate();
  log_.resize(metric_.tensors.size());
  for (std::size_t v = 0; v < log_.size(); ++v) log_[v] = log_tensor(metric_.tensors[v]);
}

Tensor2 BackgroundMetric::at(const Point2& p, int& hint) const {
  const PointLocation loc = locator_.locate(p, hint);
  hint = loc.triangle;
  const auto& tri = locator_.mesh().triangles[loc.triangle];
  Tensor2 l{0, 0, 0};
  for (int i = 0; i < 3; ++i) l = l + loc.weights[i] * log_[tri[i]];
  return exp_tensor(l);
}

Metric sample(const MetricField& field, const Mesh& mesh) {
  Metric m;
  m.tensors.resize(mesh.points.size());
  int hint = -1;
  for (std::size_t v = 0; v < mesh.points.size(); ++v)
    m.tensors[v] = field.at(mesh.points[v], hint);
  return m;
}

}  // namespace coadapt
