// Recovery on tetrahedra: the quadratic fit is exact for quadratics at every
// vertex (interior and boundary), the ZZ indicator vanishes for linear fields.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/adapt/recovery3.hpp"
#include "coadapt/mesh/volume_domain.hpp"

using namespace coadapt;

TEST(Recovery3, QuadraticFitIsExactAtEveryVertex) {
  const VolumeMesh mesh = initial_volume_mesh("ball(0,0,0,1)", ".", 0.3);
  const VolumeTopology topo(mesh);
  // u = 1 + x − 2y + 3z + x² − xy + 2yz + 0.5 z²
  std::vector<double> u;
  for (const auto& p : mesh.points) {
    const double x = p[0], y = p[1], z = p[2];
    u.push_back(1 + x - 2 * y + 3 * z + x * x - x * y + 2 * y * z + 0.5 * z * z);
  }
  const Recovered3 r = recover_derivatives3(topo, u);
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    const auto& p = mesh.points[v];
    const double x = p[0], y = p[1], z = p[2];
    ASSERT_NEAR(r.gradient[v][0], 1 + 2 * x - y, 1e-9) << v;
    ASSERT_NEAR(r.gradient[v][1], -2 - x + 2 * z, 1e-9) << v;
    ASSERT_NEAR(r.gradient[v][2], 3 + 2 * y + z, 1e-9) << v;
    const Tensor3& H = r.hessian[v];
    ASSERT_NEAR(H.m11, 2, 1e-8) << v;
    ASSERT_NEAR(H.m12, -1, 1e-8) << v;
    ASSERT_NEAR(H.m13, 0, 1e-8) << v;
    ASSERT_NEAR(H.m22, 0, 1e-8) << v;
    ASSERT_NEAR(H.m23, 2, 1e-8) << v;
    ASSERT_NEAR(H.m33, 1, 1e-8) << v;
  }
}

TEST(Recovery3, ZzIndicatorVanishesForLinearFieldsAndSeesCurvature) {
  const VolumeMesh mesh = structured_box(4, 4, 4, {0, 1, 0, 1, 0, 1});
  const VolumeTopology topo(mesh);
  std::vector<double> lin, quad;
  for (const auto& p : mesh.points) {
    lin.push_back(2 * p[0] - p[1] + 0.5 * p[2]);
    quad.push_back(p[0] * p[0] + p[1] * p[2]);
  }
  const auto eta = zz_indicators3(topo, lin, recover_derivatives3(topo, lin).gradient);
  for (const double e : eta) ASSERT_LT(e, 1e-12);
  const auto eq = zz_indicators3(topo, quad, recover_derivatives3(topo, quad).gradient);
  double s = 0;
  for (const double e : eq) s += e * e;
  EXPECT_GT(std::sqrt(s), 1e-3);
}

// A smooth field on a tetmesh mesh and its uniform refinement: the recovered
// gradient converges at every vertex, boundary ones included (a one-sided
// one-ring fit there once extrapolated errors 20× larger after refinement).
TEST(Recovery3, GradientConvergesAtBoundaryVerticesToo) {
  VolumeMesh mesh = initial_volume_mesh("ball(0,0,0,1)", ".", 0.3);
  double previous = 0;
  for (int k = 0; k < 2; ++k) {
    if (k > 0) mesh = refine_uniform(mesh);
    const VolumeTopology topo(mesh);
    std::vector<double> u;
    for (const auto& p : mesh.points) u.push_back(std::sin(2 * p[0]) * std::cos(p[1] + p[2]));
    const Recovered3 r = recover_derivatives3(topo, u);
    double worst = 0;
    for (int v = 0; v < mesh.n_vertices(); ++v) {
      const auto& p = mesh.points[v];
      const double gx = 2 * std::cos(2 * p[0]) * std::cos(p[1] + p[2]);
      const double gy = -std::sin(2 * p[0]) * std::sin(p[1] + p[2]);
      worst = std::max({worst, std::abs(r.gradient[v][0] - gx), std::abs(r.gradient[v][1] - gy),
                        std::abs(r.gradient[v][2] - gy)});
    }
    if (k > 0)
      EXPECT_LT(worst, previous / 2.5) << "max gradient error " << previous << " -> " << worst;
    EXPECT_LT(worst, 0.6);
    previous = worst;
  }
}
