// Metric algebra properties (issue: metrics) and the metric fields.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/metric.hpp"
#include "test_util.hpp"

using namespace coadapt;

namespace {

/// Random SPD tensors with anisotropy up to 1e3 and sizes over 4 decades.
std::vector<Tensor2> random_tensors(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Tensor2> out;
  for (int i = 0; i < n; ++i) {
    const double h1 = std::pow(10.0, -4 + 4 * u(rng));
    const double h2 = h1 * std::pow(10.0, 3 * u(rng));
    out.push_back(from_sizes(h1, h2, M_PI * (u(rng) - 0.5)));
  }
  return out;
}

/// Smallest eigenvalue of X^{-1/2} Y X^{-1/2}: ≥ 1 iff Y ≥ X (Loewner order).
double loewner_ratio(const Tensor2& x, const Tensor2& y) {
  const Tensor2 s = inverse(sqrt_tensor(x));
  const double a11 = s.m11 * y.m11 + s.m12 * y.m12, a12 = s.m11 * y.m12 + s.m12 * y.m22;
  const double a21 = s.m12 * y.m11 + s.m22 * y.m12, a22 = s.m12 * y.m12 + s.m22 * y.m22;
  const Tensor2 c{a11 * s.m11 + a12 * s.m12, a11 * s.m12 + a12 * s.m22, a21 * s.m12 + a22 * s.m22};
  return eigen(c).lambda2;
}

}  // namespace

TEST(Metric, EigenRoundTripAndExtremeAnisotropy) {
  for (const auto& m : random_tensors(200, 1)) {
    const auto e = eigen(m);
    const Tensor2 r = from_eigen(e.lambda1, e.lambda2, e.theta);
    EXPECT_NEAR(r.m11, m.m11, 1e-9 * e.lambda1);
    EXPECT_NEAR(r.m12, m.m12, 1e-9 * e.lambda1);
    EXPECT_NEAR(r.m22, m.m22, 1e-9 * e.lambda1);
    EXPECT_GE(e.lambda1, e.lambda2);
  }
  // Anisotropy 1e6 (eigenvalue ratio 1e12): the small eigenvalue keeps its digits.
  const Tensor2 m = from_sizes(1e-6, 1.0, 0.3);
  const auto e = eigen(m);
  EXPECT_NEAR(e.lambda1, 1e12, 1e-3);
  EXPECT_NEAR(e.lambda2, 1.0, 1e-3);  // as far as the rounded entries define it
  EXPECT_TRUE(is_spd(m));
}

TEST(Metric, EdgeLengthIsTheLogarithmicMeanOfTheEndpointLengths) {
  // ℓ = (ℓp − ℓq)/ln(ℓp/ℓq) (the exact length when the size varies
  // geometrically along the edge), also where it is evaluated by a series.
  const Point2 p{0.2, 0.3}, q{0.5, 0.1};
  const double ex = q[0] - p[0], ey = q[1] - p[1], e = std::hypot(ex, ey);
  for (const double ratio :
       {1.0, 1 + 1e-12, 1.0001, 1.05, 1.2, 1.22, 1.2223, 1.25, 2.0, 10.0, 1e3}) {
    for (const bool swap : {false, true}) {
      const double hp = 0.01, hq = 0.01 / ratio;
      const Tensor2 mp = from_sizes(hp, hp, 0), mq = from_sizes(hq, hq, 0);
      const double lp = e / hp, lq = e / hq;
      // (Near ratio 1 the formula cancels: the arithmetic mean, to O((ratio − 1)²).)
      const double expected = ratio - 1 < 1e-6 ? 0.5 * (lp + lq) : (lq - lp) / std::log(lq / lp);
      const double l = swap ? edge_length(q, p, mq, mp) : edge_length(p, q, mp, mq);
      EXPECT_NEAR(l, expected, 1e-10 * expected) << "ratio " << ratio << (swap ? " swapped" : "");
      EXPECT_GE(l, std::min(lp, lq));
      EXPECT_LE(l, std::max(lp, lq));
    }
  }
  EXPECT_EQ(edge_length(p, p, from_sizes(1, 1, 0), from_sizes(2, 2, 0)), 0.0);
}

TEST(Metric, SpdChecks) {
  EXPECT_TRUE(is_spd({2, 1, 2}));
  EXPECT_FALSE(is_spd({1, 2, 1}));
  EXPECT_FALSE(is_spd({-1, 0, -1}));
  EXPECT_FALSE(is_spd({1, 0, 0}));
  EXPECT_FALSE(is_spd({NAN, 0, 1}));
  EXPECT_FALSE(is_spd({INFINITY, 0, 1}));
  Metric m{{{1, 0, 1}, {4, 0, 4}, {1, 3, 1}}};
  EXPECT_INPUT_ERROR(m.validate("a.sol"),
                     "a.sol: vertex 3: tensor (1, 3, 1) is not symmetric positive definite");
  m.tensors[2] = {1, NAN, 1};
  EXPECT_INPUT_ERROR(m.validate("a.sol"), "a.sol: vertex 3: tensor (1, nan, 1) is not finite");
  EXPECT_INPUT_ERROR(metric_from_sizes({0.1, -1}), "vertex 2: size -1 must be positive");
}

TEST(Metric, IntersectionIsContainedInBoth) {
  const auto a = random_tensors(300, 2), b = random_tensors(300, 3);
  for (int i = 0; i < 300; ++i) {
    const Tensor2 r = intersect(a[i], b[i]);
    ASSERT_TRUE(is_spd(r));
    // The unit ball of r lies inside both: r ≥ a and r ≥ b.
    EXPECT_GE(loewner_ratio(a[i], r), 1 - 1e-6);
    EXPECT_GE(loewner_ratio(b[i], r), 1 - 1e-6);
    // And it is the smallest such in the reduction basis: one direction is tight.
    EXPECT_LE(std::min(loewner_ratio(a[i], r), loewner_ratio(b[i], r)), 1 + 1e-6);
  }
  const Tensor2 m{3, 1, 2};
  const Tensor2 same = intersect(m, m);
  EXPECT_NEAR(same.m11, 3, 1e-12);
  EXPECT_NEAR(same.m12, 1, 1e-12);
  EXPECT_NEAR(same.m22, 2, 1e-12);
  const Tensor2 bigger = intersect(m, 4.0 * m);
  EXPECT_NEAR(bigger.m11, 12, 1e-11);
}

TEST(Metric, LogEuclideanInterpolationStaysSpd) {
  const auto a = random_tensors(200, 4), b = random_tensors(200, 5), c = random_tensors(200, 6);
  for (int i = 0; i < 200; ++i) {
    for (const double t : {0.0, 0.1, 0.5, 0.9, 1.0})
      EXPECT_TRUE(is_spd(interpolate(a[i], b[i], t)));
    EXPECT_TRUE(is_spd(interpolate({0.2, 0.3, 0.5}, {a[i], b[i], c[i]})));
    const Tensor2 e = interpolate(a[i], b[i], 0.0);
    EXPECT_NEAR(e.m11, a[i].m11, 1e-9 * a[i].trace());
    const Tensor2 l = exp_tensor(log_tensor(a[i]));
    EXPECT_NEAR(l.m22, a[i].m22, 1e-9 * a[i].trace());
  }
  // The log-Euclidean mean of h⁻² and (4h)⁻² is the geometric mean (2h)⁻².
  const Tensor2 g = interpolate(isotropic(1), isotropic(4), 0.5);
  EXPECT_NEAR(g.m11, 0.25, 1e-14);
}

TEST(Metric, BoundsAndComplexity) {
  const Tensor2 b = bound(from_sizes(1e-9, 10.0, 0.4), 1e-4, 1.0, 100.0);
  const auto e = eigen(b);
  EXPECT_NEAR(1 / std::sqrt(e.lambda1), 1e-4, 1e-12);
  EXPECT_NEAR(1 / std::sqrt(e.lambda2), 1e-2, 1e-10);  // anisotropy capped at 100
  EXPECT_NEAR(e.theta, 0.4, 1e-9);
  EXPECT_INPUT_ERROR(
      [] {
        Metric m{{Tensor2{}}};
        bound(m, 1, 0.5, 10);
      }(),
      "need 0 < h_min <= h_max");

  const Mesh mesh = triangulate(Domain::lshape(), {0.2});
  const Tensor2 c = from_sizes(0.01, 0.05, 1.0);
  Metric constant{std::vector<Tensor2>(mesh.n_vertices(), c)};
  EXPECT_NEAR(complexity(mesh, constant), 3.0 * std::sqrt(c.det()),
              1e-9 * 3.0 * std::sqrt(c.det()));
  // Scaling to a target vertex count.
  const double alpha = scale_for_vertices(complexity(mesh, constant), 1000);
  for (auto& t : constant.tensors) t = alpha * t;
  EXPECT_NEAR(expected_vertices(complexity(mesh, constant)), 1000, 1e-6);
  // Boundary length in a constant metric: the L-shape's boundary (length 8)
  // has edges along x and y, of metric length |d|·√(M_11) or √(M_22).
  const Tensor2 m{4.0e4, 0, 2.5e3};  // sizes 0.005 along x, 0.02 along y
  Metric c2{std::vector<Tensor2>(mesh.n_vertices(), m)};
  // Horizontal edges 1 + 2 + 1, vertical edges 1 + 2 + 1.
  EXPECT_NEAR(boundary_length(mesh, c2), 4 * 200.0 + 4 * 50.0, 1e-9 * 1000);
  EXPECT_NEAR(expected_vertices_with_boundary(mesh, c2),
              expected_vertices(complexity(mesh, c2)) + 0.5 * 1000, 1e-6);
}

TEST(Metric, GradationBoundHoldsOnEveryEdge) {
  Mesh mesh = refine_uniform(triangulate(Domain::rectangle(0, 1, 0, 1), {0.05}));
  Metric m;
  // A jump: fine anisotropic sizes in a disc, coarse elsewhere.
  for (const auto& p : mesh.points) {
    const bool in = std::hypot(p[0] - 0.5, p[1] - 0.5) < 0.2;
    m.tensors.push_back(in ? from_sizes(1e-3, 2e-2, 0.7) : isotropic(0.2));
  }
  const double beta = 1.3;
  const int sweeps = gradate(mesh, m, beta);
  EXPECT_LT(sweeps, 50);
  const double lnb = std::log(beta);
  for (const auto& e : unique_edges(mesh)) {
    for (const auto& [p, q] : {std::pair{e[0], e[1]}, std::pair{e[1], e[0]}}) {
      const auto& a = mesh.points[p];
      const auto& b = mesh.points[q];
      const double l = std::sqrt(m.tensors[p].quad(b[0] - a[0], b[1] - a[1]));
      const Tensor2 grown = (1.0 / ((1 + l * lnb) * (1 + l * lnb))) * m.tensors[p];
      ASSERT_GE(loewner_ratio(grown, m.tensors[q]), 1 - 1e-3) << "edge " << p << "-" << q;
    }
  }
  // Anisotropy survives inside the disc.
  const auto e = eigen(m.tensors[mesh.n_vertices() / 2]);
  (void)e;
  int anisotropic = 0;
  for (const auto& t : m.tensors) anisotropic += eigen(t).lambda1 > 10 * eigen(t).lambda2;
  EXPECT_GT(anisotropic, 10);
}

TEST(MetricField, BackgroundInterpolation) {
  const Mesh mesh = triangulate(Domain::rectangle(0, 1, 0, 1), {0.1});
  Metric m;
  for (const auto& p : mesh.points) m.tensors.push_back(from_sizes(0.01 + 0.1 * p[0], 0.05, 0.3));
  const BackgroundMetric field(mesh, m);
  int hint = -1;
  for (int v = 0; v < mesh.n_vertices(); v += 7) {
    const Tensor2 t = field.at(mesh.points[v], hint);
    EXPECT_NEAR(t.m11, m.tensors[v].m11, 1e-8 * m.tensors[v].trace());
  }
  // Outside by round-off: still answers (nearest triangle).
  EXPECT_TRUE(is_spd(field.at({1 + 1e-14, 0.5}, hint)));
  Metric bad = m;
  bad.tensors[5] = {1, 2, 1};
  EXPECT_INPUT_ERROR(BackgroundMetric(mesh, bad), "vertex 6");
  const AnalyticMetric analytic([](const Point2& p) { return Tensor2{1, p[0], 1}; });
  EXPECT_NO_THROW(analytic.at({0.5, 0}, hint));
  EXPECT_INPUT_ERROR(analytic.at({2, 0}, hint),
                     "metric at (2, 0): tensor (1, 2, 1) is not symmetric positive definite");
}
