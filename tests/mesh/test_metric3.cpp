// The 3D metric algebra against hand-computed cases: eigen-decomposition,
// matrix functions, log-Euclidean interpolation, intersection, bounds,
// lengths, quality, complexity and gradation.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/metric3.hpp"
#include "coadapt/mesh/volume_domain.hpp"

using namespace coadapt;

namespace {

/// The rotation by 30° about z and then 45° about x: a frame no axis shares.
std::array<Point3, 3> frame() {
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6), r = std::sqrt(0.5);
  return {{{c, s * r, s * r}, {-s, c * r, c * r}, {0, -r, r}}};
}

void expect_near(const Tensor3& a, const Tensor3& b, double tol) {
  EXPECT_NEAR(a.m11, b.m11, tol);
  EXPECT_NEAR(a.m12, b.m12, tol);
  EXPECT_NEAR(a.m13, b.m13, tol);
  EXPECT_NEAR(a.m22, b.m22, tol);
  EXPECT_NEAR(a.m23, b.m23, tol);
  EXPECT_NEAR(a.m33, b.m33, tol);
}

}  // namespace

TEST(Metric3, EigenRoundTripAndExtremeAnisotropy) {
  const auto v = frame();
  // Eigenvalues 1e12, 1, 1e-2: sizes 1e-6, 1, 10 (anisotropy 1e7).
  const Tensor3 m = from_eigen3({1e12, 1.0, 1e-2}, v);
  const auto e = eigen3(m);
  EXPECT_NEAR(e.lambda[0] / 1e12, 1, 1e-12);
  EXPECT_NEAR(e.lambda[1], 1, 1e-4);
  EXPECT_NEAR(e.lambda[2] / 1e-2, 1, 1e-2);
  // The strong direction is found to round-off (up to sign).
  const double dot =
      e.vectors[0][0] * v[0][0] + e.vectors[0][1] * v[0][1] + e.vectors[0][2] * v[0][2];
  EXPECT_NEAR(std::abs(dot), 1, 1e-12);
  // A hand case: [[2,1,0],[1,2,0],[0,0,5]] has eigenvalues 5, 3, 1.
  const auto h = eigen3({2, 1, 0, 2, 0, 5});
  EXPECT_NEAR(h.lambda[0], 5, 1e-14);
  EXPECT_NEAR(h.lambda[1], 3, 1e-14);
  EXPECT_NEAR(h.lambda[2], 1, 1e-14);
  EXPECT_NEAR(std::abs(h.vectors[1][0]), std::sqrt(0.5), 1e-14);
  expect_near(from_eigen3(h.lambda, h.vectors), {2, 1, 0, 2, 0, 5}, 1e-13);
}

TEST(Metric3, MatrixFunctionsAndSpd) {
  const Tensor3 m = from_eigen3({16, 4, 0.25}, frame());
  expect_near(sqrt_tensor(m), from_eigen3({4, 2, 0.5}, frame()), 1e-13);
  expect_near(inverse(m), from_eigen3({1.0 / 16, 0.25, 4}, frame()), 1e-13);
  expect_near(exp_tensor(log_tensor(m)), m, 1e-12);
  expect_near(log_tensor(m), from_eigen3({std::log(16.0), std::log(4.0), std::log(0.25)}, frame()),
              1e-13);
  EXPECT_NEAR(m.det(), 16.0, 1e-12);
  EXPECT_TRUE(is_spd(m));
  EXPECT_FALSE(is_spd(from_eigen3({1, 1, -1e-3}, frame())));
  EXPECT_FALSE(is_spd({1, 2, 0, 1, 0, 1}));  // positive diagonal, indefinite
  EXPECT_FALSE(is_spd({1, 0, 0, 1, 0, NAN}));
  Metric3 bad{{isotropic3(1), {1, 2, 0, 1, 0, 1}}};
  try {
    bad.validate("test.sol");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("test.sol: vertex 2"), std::string::npos) << e.what();
  }
}

TEST(Metric3, LogEuclideanInterpolation) {
  // Commuting tensors: the interpolation is the geometric mean of the eigenvalues.
  const Tensor3 a = from_eigen3({100, 1, 1}, frame()), b = from_eigen3({1, 100, 0.01}, frame());
  expect_near(interpolate(a, b, 0.5), from_eigen3({10, 10, 0.1}, frame()), 1e-11);
  expect_near(interpolate(a, b, 0), a, 1e-11);
  expect_near(interpolate({0.25, 0.75}, {a, b}), interpolate(a, b, 0.75), 1e-11);
  // Non-commuting ones stay SPD with the geometric mean of the determinants.
  const Tensor3 c = from_eigen3({1e6, 1, 1}, {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}});
  const Tensor3 m = interpolate(c, a, 0.5);
  EXPECT_TRUE(is_spd(m));
  EXPECT_NEAR(m.det(), std::sqrt(c.det() * a.det()), 1e-8 * m.det());
}

TEST(Metric3, IntersectionIsContainedInBoth) {
  // Axis-aligned: the larger eigenvalue per axis.
  expect_near(intersect({4, 0, 0, 1, 0, 9}, {1, 0, 0, 16, 0, 1}), {4, 0, 0, 16, 0, 9}, 1e-12);
  // General: ℓ_{A∩B}(e) ≥ max(ℓ_A(e), ℓ_B(e)) for every direction, and
  // A ∩ A = A.
  const Tensor3 a = from_eigen3({100, 1, 0.1}, frame());
  const Tensor3 b = from_eigen3({50, 20, 0.5}, {{{0, 0, 1}, {1, 0, 0}, {0, 1, 0}}});
  const Tensor3 c = intersect(a, b);
  EXPECT_TRUE(is_spd(c));
  for (int i = 0; i < 200; ++i) {
    const double t = 0.7 * i, p = 0.31 * i;
    const Point3 e{std::cos(t) * std::sin(p), std::sin(t) * std::sin(p), std::cos(p)};
    EXPECT_GE(c.quad(e), std::max(a.quad(e), b.quad(e)) * (1 - 1e-10));
  }
  expect_near(intersect(a, a), a, 1e-10);
}

TEST(Metric3, BoundsKeepTheFineSize) {
  const Tensor3 m = from_sizes3({1e-4, 1.0, 100.0}, frame());
  const auto e = eigen3(bound(m, 1e-3, 10, 50));
  // h = 1e-3 (clipped up), then 1 → min(1, 50e-3) = 0.05, 100 → 10 → 0.05.
  EXPECT_NEAR(1 / std::sqrt(e.lambda[0]), 1e-3, 1e-15);
  EXPECT_NEAR(1 / std::sqrt(e.lambda[1]), 0.05, 1e-12);
  EXPECT_NEAR(1 / std::sqrt(e.lambda[2]), 0.05, 1e-12);
}

TEST(Metric3, LengthQualityAndComplexity) {
  // A constant metric: the length is √(eᵀMe); the regular tetrahedron of M
  // has quality 1 (its image under M^{-1/2} of a regular one).
  const Tensor3 m = from_sizes3({0.1, 0.5, 2}, frame());
  const Point3 p{0, 0, 0}, q{0.3, -0.2, 0.1};
  EXPECT_NEAR(edge_length(p, q, m, m), std::sqrt(m.quad(q)), 1e-14);
  // Lengths growing geometrically: the logarithmic mean (4 − 1)/ln 4.
  EXPECT_NEAR(edge_length({0, 0, 0}, {1, 0, 0}, isotropic3(1), isotropic3(0.25)), 3 / std::log(4.0),
              1e-12);
  const Tensor3 s = sqrt_tensor(inverse(m));  // M^{-1/2}
  const Point3 reg[4] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  Point3 t[4];
  for (int i = 0; i < 4; ++i)
    t[i] = {s.m11 * reg[i][0] + s.m12 * reg[i][1] + s.m13 * reg[i][2],
            s.m12 * reg[i][0] + s.m22 * reg[i][1] + s.m23 * reg[i][2],
            s.m13 * reg[i][0] + s.m23 * reg[i][1] + s.m33 * reg[i][2]};
  if (orient3d(t[0], t[1], t[2], t[3]) < 0) std::swap(t[2], t[3]);
  EXPECT_NEAR(metric_quality(t[0], t[1], t[2], t[3], m, m, m, m), 1, 1e-12);
  EXPECT_LT(metric_quality(t[0], t[1], t[3], t[2], m, m, m, m), 0);  // inverted
  EXPECT_LT(metric_quality(t[0], t[1], t[2], t[3], isotropic3(1), isotropic3(1), isotropic3(1),
                           isotropic3(1)),
            0.2);  // the same tetrahedron is a needle in the Euclidean metric
  // Complexity of a constant metric: volume × √det M = 6 × 1/(0.1·0.5·2).
  const VolumeMesh box = structured_box(3, 2, 2, {0, 3, 0, 1, 0, 2});
  EXPECT_NEAR(complexity(box, Metric3{std::vector<Tensor3>(box.n_vertices(), m)}), 6 / 0.1, 1e-10);
  EXPECT_NEAR(expected_tetrahedra(std::sqrt(2.0) / 12), 1, 1e-15);
  EXPECT_NEAR(scale_for_complexity3(10, 80), 4, 1e-14);  // C(4M) = 4^{3/2} C
}

TEST(Metric3, GradationBoundHoldsOnEveryEdge) {
  // A fine size at one corner of the cube, coarse elsewhere: after the
  // gradation the size grows at most β per unit metric length along edges.
  VolumeMesh mesh = structured_box(8, 8, 8, {0, 1, 0, 1, 0, 1});
  Metric3 metric;
  for (const auto& p : mesh.points)
    metric.tensors.push_back(p[0] + p[1] + p[2] < 0.2 ? isotropic3(0.005) : isotropic3(0.5));
  const double beta = 1.5;
  const int sweeps = gradate(mesh, metric, beta);
  EXPECT_GT(sweeps, 1);
  EXPECT_LT(sweeps, 50);
  for (const auto& t : mesh.tetrahedra)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        if (i == j) continue;
        const auto &p = mesh.points[t[i]], &q = mesh.points[t[j]];
        const Tensor3& mp = metric.tensors[t[i]];
        const Tensor3& mq = metric.tensors[t[j]];
        const Point3 e{q[0] - p[0], q[1] - p[1], q[2] - p[2]};
        const double l = std::sqrt(mp.quad(e));
        // mq is at least mp shrunk by (1 + l ln β)², up to the fixed point's tolerance.
        const double grown = mp.m11 / ((1 + l * std::log(beta)) * (1 + l * std::log(beta)));
        ASSERT_GE(mq.m11, grown * (1 - 1e-5)) << t[i] << " -> " << t[j];
      }
}

// Log-Euclidean interpolation is exact for a metric whose logarithm is
// linear: M = exp(−2x) diag(1, 4, 1)·… on an unstructured ball mesh; points
// outside the mesh take the value at the nearest place of the walk's end.
TEST(Metric3, BackgroundInterpolationIsExactForLogLinearMetrics) {
  const VolumeMesh mesh = initial_volume_mesh("ball(0,0,0,1)", ".", 0.3);
  const auto exact = [](const Point3& p) {
    return from_eigen3({std::exp(-2 * p[0] + 1), std::exp(p[1] - p[2]), std::exp(0.5 * p[2])},
                       frame());
  };
  Metric3 m;
  for (const auto& p : mesh.points) m.tensors.push_back(exact(p));
  const BackgroundMetric3 field(mesh, m);
  for (int i = 0; i < 200; ++i) {
    const double r = 0.9 * std::cbrt((i % 17) / 17.0), t = 0.37 * i, s = 0.11 * i;
    const Point3 p{r * std::cos(t) * std::sin(s), r * std::sin(t) * std::sin(s), r * std::cos(s)};
    const Tensor3 a = field(p), b = exact(p);
    ASSERT_NEAR(a.m11, b.m11, 1e-9 * b.trace()) << i;
    ASSERT_NEAR(a.m23, b.m23, 1e-9 * b.trace()) << i;
    ASSERT_NEAR(a.m33, b.m33, 1e-9 * b.trace()) << i;
  }
  EXPECT_TRUE(is_spd(field({5, 0, 0})));  // far outside: clamped, still a metric
  Metric3 short_metric{{isotropic3(1)}};
  EXPECT_THROW(BackgroundMetric3(mesh, short_metric), InputError);
}
