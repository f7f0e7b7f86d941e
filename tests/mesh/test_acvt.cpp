// The ACVT (acvt.hpp) and the Voronoi regions it integrates over: energy
// monotonicity, L-BFGS against Lloyd, exact energies, validity.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "coadapt/mesh/acvt.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/quality.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "mesh_test_fields.hpp"
#include "test_util.hpp"
#include "voronoi_regions.hpp"
#include "work_mesh.hpp"

using namespace coadapt;
using coadapt::test::largest_interior_offdiagonal;
using coadapt::test::linear2d;
using detail::WorkMesh;

// The ACVT of one metric with its reconnection Delaunay in another (the
// loop's K-Delaunay mode: generators from the error metric M, connectivity
// from K⁻¹): the energy of M goes down, the mesh stays valid with its
// boundary, and the connectivity stays (nearly) K⁻¹-Delaunay; reconnecting
// in M instead would undo it.
TEST(Acvt, ReconnectionInAnotherMetricKeepsThatConnectivity) {
  const Mesh input =
      triangulate(Domain::rectangle_with_hole(0, 1, 0, 1, 0.4, 0.6, 0.4, 0.6), {0.2});
  // Stretched along x, i.e. not aligned with K's directions (±45°).
  const AnalyticMetric M([](const Point2& p) {
    const double hy = 0.004 + 0.03 * std::abs(p[1] - 0.5);
    return Tensor2{1 / (0.03 * 0.03), 0, 1 / (hy * hy)};
  });
  RemeshOptions o;
  o.acvt.iterations = 0;
  const Tensor2 K{500.5, 499.5, 500.5};
  const AnalyticMetric k_inverse([&](const Point2&) { return inverse(K); });
  Mesh start = remesh(input, M, o);
  ASSERT_GT(delaunay_reconnect(start, k_inverse), start.n_triangles() / 10);
  for (const AcvtMethod method : {AcvtMethod::Lloyd, AcvtMethod::Lbfgs}) {
    Mesh m = start;
    AcvtOptions a;
    a.method = method;
    a.iterations = 8;
    a.connectivity = &k_inverse;
    const auto r = optimize_acvt(m, M, a);
    ASSERT_TRUE(m.check().ok) << m.check().message;
    EXPECT_EQ(m.n_vertices(), start.n_vertices());
    EXPECT_EQ(m.vertex_kinds, start.vertex_kinds);
    EXPECT_NEAR(m.area(), start.area(), 1e-12);
    // (Measured: 3.09 -> 1.42 Lloyd, 1.92 L-BFGS; the reconnection in K⁻¹
    // may raise M's energy, so no monotonicity is asked.)
    EXPECT_LT(r.energy.back(), 0.8 * r.energy.front());
    // The ACVT's flips test only around the vertices that moved far: a
    // few remain for the exact reconnection.
    EXPECT_LT(delaunay_reconnect(m, k_inverse), m.n_triangles() / 50);
    EXPECT_LE(largest_interior_offdiagonal(m, K), 1e-12);
    // Reconnecting in M: far from K⁻¹-Delaunay.
    Mesh own = start;
    a.connectivity = nullptr;
    optimize_acvt(own, M, a);
    EXPECT_GT(delaunay_reconnect(own, k_inverse), own.n_triangles() / 10);
  }
}

TEST(Acvt, LloydEnergyNeverIncreases) {
  const auto field = linear2d(2e-3, 0.03);
  RemeshOptions o;
  o.acvt.iterations = 0;
  Mesh m = remesh(structured_rectangle(10, 10), field, o);
  AcvtOptions a;
  a.method = AcvtMethod::Lloyd;
  a.iterations = 30;
  const auto r = optimize_acvt(m, field, a);
  ASSERT_EQ(r.energy.size(), 31u);
  for (std::size_t k = 1; k < r.energy.size(); ++k)
    EXPECT_LE(r.energy[k], r.energy[k - 1] * (1 + 1e-12)) << "iteration " << k;
  EXPECT_LT(r.energy.back(), 0.99 * r.energy.front());
  EXPECT_TRUE(m.check().ok);
}

TEST(Acvt, LbfgsReachesLloydsFiftyIterationEnergyInAFraction) {
  const auto field = linear2d(1e-3, 0.02);
  RemeshOptions o;
  o.acvt.iterations = 0;
  const Mesh unit = remesh(structured_rectangle(10, 10), field, o);
  AcvtReport r[2];
  for (int k = 0; k < 2; ++k) {
    Mesh m = unit;
    AcvtOptions a;
    a.method = k == 0 ? AcvtMethod::Lloyd : AcvtMethod::Lbfgs;
    a.iterations = k == 0 ? 50 : 25;
    r[k] = optimize_acvt(m, field, a);
    EXPECT_TRUE(m.check().ok);
  }
  EXPECT_EQ(r[0].energy.front(), r[1].energy.front());
  // The first L-BFGS step is the Lloyd step (reconnected after it, as
  // Lloyd's sweeps are, when asked to after every step).
  {
    Mesh m = unit;
    AcvtOptions a;
    a.iterations = 1;
    a.lbfgs_reconnect_every = 1;
    const AcvtReport one = optimize_acvt(m, field, a);
    EXPECT_NEAR(one.energy[1], r[0].energy[1], 1e-12 * r[0].energy[1]);
  }
  std::size_t reached = 0;
  while (reached < r[1].energy.size() && r[1].energy[reached] > r[0].energy.back()) ++reached;
  // Measured: 11 iterations (15 without the scaling of the preconditioner).
  EXPECT_LE(reached, 13u) << "L-BFGS energies: " << ::testing::PrintToString(r[1].energy);
  EXPECT_LT(r[1].energy.back(), r[0].energy.back());
}

TEST(Acvt, IsotropicCvtOfUniformDensityIsNearlyEquilateral) {
  Mesh m = triangulate(Domain::rectangle(0, 1, 0, 1), {0.04});
  const AnalyticMetric uniform([](const Point2&) { return isotropic(0.03); });
  AcvtOptions a;
  a.isotropic = true;
  a.iterations = 60;
  const auto r = optimize_acvt(m, uniform, a);
  ASSERT_TRUE(m.check().ok);
  EXPECT_LT(r.energy.back(), r.energy.front());
  EXPECT_GE(euclidean_quality(m).quality_mean, 0.97);
}

namespace {
/// E = Σ_K ∫_K min_i (y − z_i)ᵀ M (y − z_i) over K's vertices (M constant),
/// by the centroid rule on K subdivided into 32² triangles.
double brute_force_energy(const Mesh& m, const Tensor2& M) {
  const int n = 32;
  double e = 0;
  for (const auto& t : m.triangles) {
    const Point2 &a = m.points[t[0]], &b = m.points[t[1]], &c = m.points[t[2]];
    const double area = signed_area(a, b, c) / (n * n);
    auto f = [&](double u, double v) {  // barycentric (1−u−v, u, v)
      const Point2 y{a[0] + u * (b[0] - a[0]) + v * (c[0] - a[0]),
                     a[1] + u * (b[1] - a[1]) + v * (c[1] - a[1])};
      double best = INFINITY;
      for (const int k : t)
        best = std::min(best, M.quad(y[0] - m.points[k][0], y[1] - m.points[k][1]));
      return best;
    };
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j) {
        e += area * f((i + 1.0 / 3) / n, (j + 1.0 / 3) / n);  // upright sub-triangle
        if (i + j + 1 < n) e += area * f((i + 2.0 / 3) / n, (j + 2.0 / 3) / n);  // inverted one
      }
  }
  return e;
}
}  // namespace

TEST(Acvt, EnergyOfRightIsoscelesTrianglesIsExact) {
  // Each right isosceles triangle with legs h: the square (h/2)² at the right
  // angle, h⁴/24, and at each other vertex the triangle (0, (−h/2, 0),
  // (−h/2, h/2)) (relative), area/6 (|u|² + |w|² + u·w) = h⁴/48: h⁴/12 in all.
  const int n = 8;
  Mesh m = structured_rectangle(n, n);
  const AnalyticMetric identity([](const Point2&) { return Tensor2{}; });
  AcvtOptions a;
  a.iterations = 0;
  const auto r = optimize_acvt(m, identity, a);
  EXPECT_NEAR(r.energy[0], 2.0 * n * n * std::pow(1.0 / n, 4) / 12, 1e-15);
}

TEST(Acvt, EnergyMatchesQuadratureOnObtuseAndAcuteTriangles) {
  // A unit mesh of an anisotropic metric measured in the constant metric of
  // two of its points: a mix of obtuse triangles (regions clipped by the
  // bisectors) and acute ones (the closed form around the circumcentre).
  const auto field = linear2d(0.02, 0.1);
  RemeshOptions o;
  o.acvt.iterations = 0;
  const Mesh base = remesh(structured_rectangle(4, 4), field, o);
  int hint = -1;
  for (const Tensor2 M : {field.at({0.5, 0.5}, hint), field.at({0.3, 0.2}, hint)}) {
    Mesh m = base;
    const AnalyticMetric constant([M](const Point2&) { return M; });
    AcvtOptions a;
    a.iterations = 0;
    int obtuse = 0;
    for (const auto& t : m.triangles)
      for (int i = 0; i < 3; ++i) {
        const auto &p = m.points[t[i]], &q = m.points[t[(i + 1) % 3]],
                   &s = m.points[t[(i + 2) % 3]];
        const double d = M.m11 * (q[0] - p[0]) * (s[0] - p[0]) +
                         M.m12 * ((q[0] - p[0]) * (s[1] - p[1]) + (q[1] - p[1]) * (s[0] - p[0])) +
                         M.m22 * (q[1] - p[1]) * (s[1] - p[1]);
        obtuse += d < 0;
      }
    ASSERT_GT(obtuse, 10) << "the test needs obtuse triangles";
    ASSERT_LT(obtuse, static_cast<int>(m.triangles.size()) - 10) << "and acute ones";
    const auto r = optimize_acvt(m, constant, a);
    EXPECT_NEAR(r.energy[0], brute_force_energy(m, M), 2e-3 * r.energy[0])
        << "M = " << M.m11 << " " << M.m12 << " " << M.m22;
  }
}

// The ACVT's closed-form regions of a triangle obtuse in M against the
// triangle clipped by the metric bisectors, on random anisotropic metrics
// (anisotropy up to 10⁴) and triangles obtuse at a random vertex; and the
// three regions partition the triangle.
TEST(VoronoiRegions, ObtuseClosedFormMatchesClipping) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1), ang(0, 3.141592653589793);
  int tested = 0;
  for (int trial = 0; trial < 20000 && tested < 2000; ++trial) {
    const double th = ang(rng), l1 = std::pow(10.0, 2 * u(rng)), l2 = std::pow(10.0, 2 * u(rng));
    const double c = std::cos(th), s = std::sin(th);
    const Tensor2 M{l1 * c * c + l2 * s * s, (l1 - l2) * c * s, l1 * s * s + l2 * c * c};
    Point2 P[3];
    for (auto& p : P) p = {u(rng), u(rng)};
    const double area2 =
        (P[1][0] - P[0][0]) * (P[2][1] - P[0][1]) - (P[1][1] - P[0][1]) * (P[2][0] - P[0][0]);
    if (area2 < 1e-3) continue;  // positively oriented, not degenerate
    for (int o = 0; o < 3; ++o) {
      const Point2 &po = P[o], &pj = P[(o + 1) % 3], &pk = P[(o + 2) % 3];
      detail::RegionMoments r[3];
      if (!detail::obtuse_regions(po, pj, pk, M, r[0], r[1], r[2])) continue;
      ++tested;
      const Point2* z[3] = {&po, &pj, &pk};
      double sum = 0;
      for (int i = 0; i < 3; ++i) {
        const auto ref = detail::clipped_region(*z[i], *z[(i + 1) % 3], *z[(i + 2) % 3], M);
        const double scale = area2 * (1 + std::abs(M.m11) + std::abs(M.m22));
        EXPECT_NEAR(r[i].a2, ref.a2, 1e-9 * area2) << "trial " << trial << " vertex " << i;
        EXPECT_NEAR(r[i].sx6, ref.sx6, 1e-9 * area2 * 6) << "trial " << trial;
        EXPECT_NEAR(r[i].sy6, ref.sy6, 1e-9 * area2 * 6) << "trial " << trial;
        EXPECT_NEAR(r[i].energy24(M), ref.energy24(M), 1e-8 * scale * 24) << "trial " << trial;
        EXPECT_GE(r[i].a2, 0) << "trial " << trial;
        sum += r[i].a2;
      }
      EXPECT_NEAR(sum, area2, 1e-12 * area2);
    }
  }
  EXPECT_GT(tested, 1000);
}

// Not obtuse at the vertex asked: nothing is written, false.
TEST(VoronoiRegions, ObtuseClosedFormRefusesOtherTriangles) {
  detail::RegionMoments r[3];
  r[0].a2 = 42;
  // Right-angled at the origin in the identity metric (dᵀMd' = 0): not obtuse.
  EXPECT_FALSE(detail::obtuse_regions({0, 0}, {1, 0}, {0, 1}, Tensor2{}, r[0], r[1], r[2]));
  EXPECT_EQ(r[0].a2, 42);
  // Obtuse at the origin but negatively oriented.
  EXPECT_FALSE(detail::obtuse_regions({0, 0}, {-1, 0.2}, {1, 0.2}, Tensor2{}, r[0], r[1], r[2]));
  // Obtuse at the origin, positively oriented; the same triangle in a
  // metric 100× coarser along x is acute there.
  EXPECT_TRUE(detail::obtuse_regions({0, 0}, {1, 0.2}, {-1, 0.2}, Tensor2{}, r[0], r[1], r[2]));
  EXPECT_FALSE(
      detail::obtuse_regions({0, 0}, {1, 0.2}, {-1, 0.2}, Tensor2{1e-4, 0, 1}, r[0], r[1], r[2]));
}
