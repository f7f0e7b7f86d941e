// The 3D metric algebra.
#include "coadapt/mesh/metric3.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "coadapt/common/error.hpp"
#include "metric_detail.hpp"

namespace coadapt {

namespace {

std::string str(const Tensor3& m) {
  return detail::concat("(", m.m11, ", ", m.m12, ", ", m.m13, ", ", m.m22, ", ", m.m23, ", ", m.m33,
                        ")");
}

Eigen::Matrix3d matrix(const Tensor3& m) {
  Eigen::Matrix3d a;
  a << m.m11, m.m12, m.m13, m.m12, m.m22, m.m23, m.m13, m.m23, m.m33;
  return a;
}
Tensor3 tensor(const Eigen::Matrix3d& a) {
  // Symmetrised: products of symmetric factors carry round-off asymmetry.
  return {a(0, 0), 0.5 * (a(0, 1) + a(1, 0)), 0.5 * (a(0, 2) + a(2, 0)),
          a(1, 1), 0.5 * (a(1, 2) + a(2, 1)), a(2, 2)};
}

template <typename F>
Tensor3 apply(const Tensor3& m, F f) {
  const auto e = eigen3(m);
  return from_eigen3({f(e.lambda[0]), f(e.lambda[1]), f(e.lambda[2])}, e.vectors);
}

}  // namespace

EigenDecomposition3 eigen3(const Tensor3& m) {
  // Scaled to unit largest entry first: Eigen's tolerances are absolute.
  const Eigen::Matrix3d a = matrix(m);
  const double scale = a.cwiseAbs().maxCoeff();
  EigenDecomposition3 e;
  if (!(scale > 0) || !std::isfinite(scale)) {
    e.lambda = {scale, scale, scale};
    return e;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(a / scale);
  // Eigen sorts ascending; ours is descending.
  for (int i = 0; i < 3; ++i) {
    e.lambda[i] = scale * solver.eigenvalues()(2 - i);
    const auto v = solver.eigenvectors().col(2 - i);
    e.vectors[i] = {v(0), v(1), v(2)};
  }
  return e;
}

Tensor3 from_eigen3(const std::array<double, 3>& l, const std::array<Point3, 3>& v) {
  Tensor3 t{0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    const auto& x = v[i];
    t.m11 += l[i] * x[0] * x[0];
    t.m12 += l[i] * x[0] * x[1];
    t.m13 += l[i] * x[0] * x[2];
    t.m22 += l[i] * x[1] * x[1];
    t.m23 += l[i] * x[1] * x[2];
    t.m33 += l[i] * x[2] * x[2];
  }
  return t;
}

Tensor3 from_sizes3(const std::array<double, 3>& h, const std::array<Point3, 3>& v) {
  return from_eigen3({1 / (h[0] * h[0]), 1 / (h[1] * h[1]), 1 / (h[2] * h[2])}, v);
}

bool is_spd(const Tensor3& m) {
  for (const double x : {m.m11, m.m12, m.m13, m.m22, m.m23, m.m33})
    if (!std::isfinite(x)) return false;
  if (!(m.m11 > 0 && m.m22 > 0 && m.m33 > 0)) return false;
  return eigen3(m).lambda[2] > 0;
}

Tensor3 log_tensor(const Tensor3& m) {
  return apply(m, [](double l) { return std::log(l); });
}
Tensor3 exp_tensor(const Tensor3& m) {
  return apply(m, [](double l) { return std::exp(l); });
}
Tensor3 sqrt_tensor(const Tensor3& m) {
  return apply(m, [](double l) { return std::sqrt(std::max(0.0, l)); });
}
Tensor3 inverse(const Tensor3& m) {
  return apply(m, [](double l) { return 1 / l; });
}

Tensor3 interpolate(const std::vector<double>& weights, const std::vector<Tensor3>& tensors) {
  COADAPT_ASSERT(weights.size() == tensors.size());
  Tensor3 sum{0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < tensors.size(); ++i) sum = sum + weights[i] * log_tensor(tensors[i]);
  return exp_tensor(sum);
}

Tensor3 interpolate(const Tensor3& a, const Tensor3& b, double t) {
  return exp_tensor((1 - t) * log_tensor(a) + t * log_tensor(b));
}

Tensor3 intersect(const Tensor3& a, const Tensor3& b) {
  // C = A^{-1/2} B A^{-1/2} = Q diag(μ) Qᵀ; A ∩ B = A^{1/2} Q diag(max(1, μ)) Qᵀ A^{1/2}.
  const Eigen::Matrix3d s = matrix(sqrt_tensor(a));
  const Eigen::Matrix3d si = matrix(inverse(sqrt_tensor(a)));
  const Tensor3 c = tensor(si * matrix(b) * si);
  const auto e = eigen3(c);
  const Tensor3 d = from_eigen3(
      {std::max(1.0, e.lambda[0]), std::max(1.0, e.lambda[1]), std::max(1.0, e.lambda[2])},
      e.vectors);
  return tensor(s * matrix(d) * s);
}

Tensor3 bound(const Tensor3& m, double h_min, double h_max, double max_anisotropy) {
  const auto e = eigen3(m);
  std::array<double, 3> h{};
  for (int i = 0; i < 3; ++i) h[i] = std::clamp(1 / std::sqrt(e.lambda[i]), h_min, h_max);
  // h[0] is the smallest size (largest eigenvalue).
  for (int i = 1; i < 3; ++i) h[i] = std::min(h[i], max_anisotropy * h[0]);
  return from_sizes3(h, e.vectors);
}

double edge_length(const Point3& p, const Point3& q, const Tensor3& mp, const Tensor3& mq) {
  const Point3 e{q[0] - p[0], q[1] - p[1], q[2] - p[2]};
  return detail::logarithmic_mean(std::sqrt(std::max(0.0, mp.quad(e))),
                                  std::sqrt(std::max(0.0, mq.quad(e))));
}

double metric_quality(const Point3& a, const Point3& b, const Point3& c, const Point3& d,
                      const Tensor3& ma, const Tensor3& mb, const Tensor3& mc, const Tensor3& md) {
  const Tensor3 m = 0.25 * (((ma + mb) + mc) + md);
  const Point3* p[4] = {&a, &b, &c, &d};
  double s = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      s += m.quad({(*p[j])[0] - (*p[i])[0], (*p[j])[1] - (*p[i])[1], (*p[j])[2] - (*p[i])[2]});
  const Point3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]},
      w{d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  const double vol = (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
                      u[2] * (v[0] * w[1] - v[1] * w[0])) /
                     6;
  if (!(s > 0) || !(vol > 0)) return vol > 0 ? 0 : std::min(0.0, vol);
  const double mv = vol * std::sqrt(std::max(0.0, m.det()));
  return 12 * std::cbrt(9 * mv * mv) / s;
}

void Metric3::validate(const std::string& what) const {
  for (int v = 0; v < n_vertices(); ++v) {
    const Tensor3& m = tensors[v];
    COADAPT_CHECK(is_spd(m), what, ": vertex ", v + 1, ": tensor ", str(m),
                  " is not symmetric positive definite and finite");
  }
}

double complexity(const VolumeMesh& mesh, const Metric3& metric) {
  COADAPT_CHECK(metric.n_vertices() == mesh.n_vertices(), "metric has ", metric.n_vertices(),
                " tensors for ", mesh.n_vertices(), " vertices");
  double c = 0;
  for (const auto& t : mesh.tetrahedra) {
    const auto &a = mesh.points[t[0]], &b = mesh.points[t[1]], &p = mesh.points[t[2]],
               &d = mesh.points[t[3]];
    const Point3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{p[0] - a[0], p[1] - a[1], p[2] - a[2]},
        w{d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    const double vol = (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
                        u[2] * (v[0] * w[1] - v[1] * w[0])) /
                       6;
    double s = 0;
    for (const int k : t) s += std::sqrt(std::max(0.0, metric.tensors[k].det()));
    c += vol * s / 4;
  }
  return c;
}

double scale_for_complexity3(double complexity, double target) {
  COADAPT_CHECK(complexity > 0 && std::isfinite(complexity), "metric complexity ", complexity,
                " must be positive and finite");
  COADAPT_CHECK(target > 0 && std::isfinite(target), "target complexity ", target,
                " must be positive");
  return std::pow(target / complexity, 2.0 / 3.0);
}

int gradate(const VolumeMesh& mesh, Metric3& metric, double beta, int max_sweeps) {
  COADAPT_CHECK(beta > 1 && std::isfinite(beta), "gradation ", beta, " must be > 1");
  COADAPT_CHECK(metric.n_vertices() == mesh.n_vertices(), "metric has ", metric.n_vertices(),
                " tensors for ", mesh.n_vertices(), " vertices");
  std::vector<std::array<int, 2>> edges;
  edges.reserve(7 * mesh.tetrahedra.size());
  for (const auto& t : mesh.tetrahedra)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) edges.push_back({std::min(t[i], t[j]), std::max(t[i], t[j])});
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const double lnb = std::log(beta);
  auto& m = metric.tensors;
  auto spread = [&](int from, int to) {
    const auto& p = mesh.points[from];
    const auto& q = mesh.points[to];
    const double l = std::sqrt(m[from].quad({q[0] - p[0], q[1] - p[1], q[2] - p[2]}));
    const double eta = 1.0 / ((1 + l * lnb) * (1 + l * lnb));
    const Tensor3 r = intersect(m[to], eta * m[from]);
    const Tensor3& o = m[to];
    const double change = std::abs(r.m11 - o.m11) + std::abs(r.m12 - o.m12) +
                          std::abs(r.m13 - o.m13) + std::abs(r.m22 - o.m22) +
                          std::abs(r.m23 - o.m23) + std::abs(r.m33 - o.m33);
    if (change <= 1e-6 * o.trace()) return false;
    m[to] = r;
    return true;
  };
  return detail::sweep_to_fixed_point(edges, spread, max_sweeps);
}

struct TetLocator::Impl {
  VolumeMesh mesh;
  std::vector<std::array<int, 4>> neighbour;  ///< across the face opposite vertex i; -1 outside
  Point3 lo{}, cell{};
  int n[3] = {1, 1, 1};
  std::vector<int> start;

  std::array<double, 4> barycentric(int t, const Point3& p) const {
    const auto& T = mesh.tetrahedra[t];
    const Point3 &a = mesh.points[T[0]], &b = mesh.points[T[1]], &c = mesh.points[T[2]],
                 &d = mesh.points[T[3]];
    auto vol = [](const Point3& x, const Point3& y, const Point3& z, const Point3& w) {
      const double u[3] = {y[0] - x[0], y[1] - x[1], y[2] - x[2]},
                   v[3] = {z[0] - x[0], z[1] - x[1], z[2] - x[2]},
                   q[3] = {w[0] - x[0], w[1] - x[1], w[2] - x[2]};
      return u[0] * (v[1] * q[2] - v[2] * q[1]) - u[1] * (v[0] * q[2] - v[2] * q[0]) +
             u[2] * (v[0] * q[1] - v[1] * q[0]);
    };
    const double V = vol(a, b, c, d);
    return {vol(p, b, c, d) / V, vol(a, p, c, d) / V, vol(a, b, p, d) / V, vol(a, b, c, p) / V};
  }
  int bucket(const Point3& p) const {
    int idx[3];
    for (int k = 0; k < 3; ++k)
      idx[k] = std::clamp(static_cast<int>((p[k] - lo[k]) / cell[k]), 0, n[k] - 1);
    return (idx[2] * n[1] + idx[1]) * n[0] + idx[0];
  }
};

TetLocator::TetLocator(const VolumeMesh& mesh) : impl_(std::make_unique<Impl>()) {
  COADAPT_CHECK(!mesh.tetrahedra.empty(), "point location: the mesh has no tetrahedra");
  auto& d = *impl_;
  d.mesh = mesh;
  // Face adjacency by sorted vertex triples.
  std::vector<std::pair<std::array<int, 3>, int>> faces;
  faces.reserve(4 * mesh.tetrahedra.size());
  for (int t = 0; t < mesh.n_tetrahedra(); ++t)
    for (int i = 0; i < 4; ++i) {
      std::array<int, 3> f{};
      int k = 0;
      for (int j = 0; j < 4; ++j)
        if (j != i) f[k++] = mesh.tetrahedra[t][j];
      std::sort(f.begin(), f.end());
      faces.push_back({f, 4 * t + i});
    }
  std::sort(faces.begin(), faces.end());
  d.neighbour.assign(mesh.tetrahedra.size(), {-1, -1, -1, -1});
  for (std::size_t k = 0; k + 1 < faces.size(); ++k)
    if (faces[k].first == faces[k + 1].first) {
      const int a = faces[k].second, b = faces[k + 1].second;
      d.neighbour[a / 4][a % 4] = b / 4;
      d.neighbour[b / 4][b % 4] = a / 4;
    }
  Point3 hi = mesh.points[0];
  d.lo = mesh.points[0];
  for (const auto& p : mesh.points)
    for (int k = 0; k < 3; ++k) {
      d.lo[k] = std::min(d.lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  const double cells = std::max(1.0, std::cbrt(mesh.n_tetrahedra() / 4.0));
  for (int k = 0; k < 3; ++k) {
    d.n[k] = static_cast<int>(cells);
    d.cell[k] = std::max((hi[k] - d.lo[k]) / d.n[k], 1e-300);
  }
  d.start.assign(static_cast<std::size_t>(d.n[0]) * d.n[1] * d.n[2], -1);
  for (int t = 0; t < mesh.n_tetrahedra(); ++t) {
    Point3 c{0, 0, 0};
    for (const int v : mesh.tetrahedra[t])
      for (int k = 0; k < 3; ++k) c[k] += mesh.points[v][k] / 4;
    d.start[d.bucket(c)] = t;
  }
  // Empty buckets take the last filled one before them.
  int fill = 0;
  for (auto& s : d.start) s = s >= 0 ? (fill = s) : fill;
}

TetLocator::~TetLocator() = default;
TetLocator::TetLocator(TetLocator&&) noexcept = default;
const VolumeMesh& TetLocator::mesh() const { return impl_->mesh; }

TetLocator::Location TetLocator::locate(const Point3& p) const {
  const auto& d = *impl_;
  int t = d.start[d.bucket(p)];
  std::array<double, 4> b = d.barycentric(t, p);
  for (int step = 0; step < 100000; ++step) {
    int worst = 0;
    for (int i = 1; i < 4; ++i)
      if (b[i] < b[worst]) worst = i;
    if (b[worst] >= -1e-12 || d.neighbour[t][worst] < 0) break;
    t = d.neighbour[t][worst];
    b = d.barycentric(t, p);
  }
  double sum = 0;
  for (auto& x : b) sum += (x = std::max(0.0, x));
  for (auto& x : b) x /= sum;
  return {t, b};
}

double TetLocator::interpolate(const std::vector<double>& values, const Point3& p) const {
  const Location l = locate(p);
  const auto& T = impl_->mesh.tetrahedra[l.tetrahedron];
  double s = 0;
  for (int i = 0; i < 4; ++i) s += l.weights[i] * values[T[i]];
  return s;
}

struct BackgroundMetric3::Impl {
  explicit Impl(const VolumeMesh& m) : locator(m) {}
  TetLocator locator;
  std::vector<Tensor3> log;
};

BackgroundMetric3::BackgroundMetric3(const VolumeMesh& mesh, const Metric3& metric,
                                     const std::string& what) {
  COADAPT_CHECK(metric.n_vertices() == mesh.n_vertices(), what, " has ", metric.n_vertices(),
                " tensors for the ", mesh.n_vertices(), " vertices of its mesh");
  COADAPT_CHECK(!mesh.tetrahedra.empty(), what, ": the background mesh has no tetrahedra");
  metric.validate(what);
  impl_ = std::make_unique<Impl>(mesh);
  impl_->log.reserve(metric.tensors.size());
  for (const auto& t : metric.tensors) impl_->log.push_back(log_tensor(t));
}

BackgroundMetric3::~BackgroundMetric3() = default;
BackgroundMetric3::BackgroundMetric3(BackgroundMetric3&&) noexcept = default;

Tensor3 BackgroundMetric3::operator()(const Point3& p) const {
  const auto& d = *impl_;
  const TetLocator::Location l = d.locator.locate(p);
  const auto& T = d.locator.mesh().tetrahedra[l.tetrahedron];
  Tensor3 sum{0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 4; ++i) sum = sum + l.weights[i] * d.log[T[i]];
  return exp_tensor(sum);
}

}  // namespace coadapt
