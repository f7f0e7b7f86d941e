// The 3D error metric against hand-computed cases: the interpolation
// estimate exact for a quadratic, the model error scale-free and of the
// algebra's value, the K⁻¹ alignment shape, the element anisotropy.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/adapt/error_metric3.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/volume_domain.hpp"

using namespace coadapt;

namespace {
VolumeMesh reference_tet() {
  VolumeMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.tetrahedra = {{0, 1, 2, 3}};
  return m;
}
}  // namespace

// q = x² on the reference tetrahedron: Π q − q = x − x², and
// ∫ (x − x²)² = ½ ∫₀¹ x²(1 − x)⁴ dx = ½ B(3, 5) = 1/210.
TEST(ErrorMetric3, InterpolationEstimateIsExactForAQuadratic) {
  const VolumeMesh m = reference_tet();
  const std::vector<Tensor3> Q(4, Tensor3{2, 0, 0, 0, 0, 0});
  const ErrorEstimate e = interpolation_estimate3(m, Q);
  ASSERT_EQ(e.cell_squared.size(), 1u);
  EXPECT_NEAR(e.cell_squared[0], 1.0 / 210, 1e-15);
  EXPECT_NEAR(e.total, std::sqrt(1.0 / 210), 1e-15);
  // q = xy (H with m12 = 1): Π q − q = −xy there, and ∫ x²y² = 2!2!/7! = 4/5040.
  const std::vector<Tensor3> Qxy(4, Tensor3{0, 1, 0, 0, 0, 0});
  EXPECT_NEAR(interpolation_estimate3(m, Qxy).cell_squared[0], 4.0 / 5040, 1e-15);
}

// M = c I on the unit cube with Q = I: e = tr(Q)/c = 3/c, C = c^{3/2}, so the
// L² model error at equal complexity, (3/c)·(c^{3/2})^{2/3} = 3, and the H¹
// one, (3/c)·√c·(c^{3/2})^{1/3} = 3, whatever c.
TEST(ErrorMetric3, ModelErrorIsScaleFreeAndOfTheAlgebrasValue) {
  const VolumeMesh m = structured_box(3, 3, 3, {0, 1, 0, 1, 0, 1});
  const std::vector<Tensor3> Q(m.n_vertices(), Tensor3{});
  for (const double c : {1.0, 7.0, 400.0}) {
    Metric3 M;
    M.tensors.assign(m.n_vertices(), c * Tensor3{});
    EXPECT_NEAR(model_error_at_equal_complexity3(m, Q, M, ErrorNorm::L2), 3, 1e-9) << c;
    EXPECT_NEAR(model_error_at_equal_complexity3(m, Q, M, ErrorNorm::H1), 3, 1e-9) << c;
  }
  // A shape other than Q's costs: sizes (1, 1, 1/4)·s at equal complexity.
  Metric3 stretched;
  stretched.tensors.assign(m.n_vertices(), Tensor3{1, 0, 0, 1, 0, 16});
  // e = 1 + 1 + 1/16, C = 4: L² 2.0625 · 4^{2/3}.
  EXPECT_NEAR(model_error_at_equal_complexity3(m, Q, stretched, ErrorNorm::L2),
              2.0625 * std::pow(4.0, 2.0 / 3), 1e-9);
}

// K = diag(100, 1, 1): K⁻¹'s unit elements are 10 times longer along x; at
// unit determinant the sizes are (10, 1, 1)/10^{1/3}. Half the weight gives
// √10, a cap of 4 gives 4.
TEST(ErrorMetric3, DiffusionShapeIsKInverseAtUnitDeterminant) {
  const std::array<double, 6> K{100, 0, 0, 1, 0, 1};
  const auto sizes = [](const Tensor3& t) {
    const EigenDecomposition3 e = eigen3(t);
    return std::array<double, 3>{1 / std::sqrt(e.lambda[2]), 1 / std::sqrt(e.lambda[1]),
                                 1 / std::sqrt(e.lambda[0])};
  };
  const Tensor3 full = diffusion_shape3(K, 1, 1e6);
  EXPECT_NEAR(full.det(), 1, 1e-12);
  const auto h = sizes(full);
  EXPECT_NEAR(h[0] / h[2], 10, 1e-9);
  EXPECT_NEAR(h[1] / h[2], 1, 1e-9);
  EXPECT_NEAR(full.m11, std::pow(10.0, 2.0 / 3) / 100, 1e-12);
  const auto half = sizes(diffusion_shape3(K, 0.5, 1e6));
  EXPECT_NEAR(half[0] / half[2], std::sqrt(10.0), 1e-9);
  const auto capped = sizes(diffusion_shape3(K, 1, 4));
  EXPECT_NEAR(capped[0] / capped[2], 4, 1e-9);
  // A rotated K: the long axis follows its strong direction.
  const double a = 1.0 / 3;  // K = d dᵀ + 0.01 (I − d dᵀ), d = (1,1,1)/√3
  const double kd = 0.01 + 0.99 * a, ko = 0.99 * a;
  const Tensor3 r = diffusion_shape3({kd, ko, ko, kd, ko, kd}, 1, 1e6);
  const EigenDecomposition3 e = eigen3(r);
  const Point3 d = e.vectors[2];  // the smallest eigenvalue: the longest size
  EXPECT_NEAR(std::abs(d[0] + d[1] + d[2]) / std::sqrt(3.0), 1, 1e-9);
  EXPECT_NEAR(std::sqrt(e.lambda[0] / e.lambda[2]), 10, 1e-6);
  EXPECT_THROW(diffusion_shape3({1, 2, 0, 1, 0, 1}, 1, 10), InputError);
}

TEST(ErrorMetric3, AlignmentIntersectsOnlyWhereKIsAnisotropic) {
  const VolumeMesh m = structured_box(2, 2, 2, {0, 1, 0, 1, 0, 1});
  ProblemSpec iso;
  iso.dimension = 3;
  iso.domain = "box(0,1,0,1,0,1)";
  Metric3 M;
  M.tensors.assign(m.n_vertices(), 16 * Tensor3{});
  EXPECT_EQ(intersect_diffusion_alignment3(m, M, Problem(iso), 1, 100), 0);
  EXPECT_EQ(M.tensors[0], 16 * Tensor3{});
  ProblemSpec aniso = iso;
  aniso.diffusion = "100; 0; 0; 1; 0; 1";
  EXPECT_EQ(intersect_diffusion_alignment3(m, M, Problem(aniso), 1, 100), m.n_vertices());
  // Finer than both: y and z sizes shrink to the aligned shape's, x keeps 1/4.
  const Tensor3& t = M.tensors[0];
  EXPECT_NEAR(t.m11, 16, 1e-9);
  EXPECT_NEAR(t.m22, 16 * std::pow(10.0, 2.0 / 3), 1e-6);
  EXPECT_NEAR(t.m33, t.m22, 1e-9);
}

TEST(ErrorMetric3, TetAnisotropyIsTheSizeRatioOfItsMetric) {
  const double s3 = std::sqrt(3.0), s23 = std::sqrt(2.0 / 3);
  const Point3 a{0, 0, 0}, b{1, 0, 0}, c{0.5, s3 / 2, 0}, d{0.5, s3 / 6, s23};
  EXPECT_NEAR(tet_anisotropy(a, b, c, d), 1, 1e-12);
  const auto stretch = [](Point3 p) { return Point3{10 * p[0], p[1], p[2]}; };
  EXPECT_NEAR(tet_anisotropy(stretch(a), stretch(b), stretch(c), stretch(d)), 10, 1e-9);
  // The Kuhn cube's six tetrahedra: √(2 + √3)… at most 2.5 or so, and ≥ 1.
  const VolumeMesh box = structured_box(1, 1, 1, {0, 1, 0, 1, 0, 1});
  const double k = max_tet_anisotropy(box);
  EXPECT_GT(k, 1.5);
  EXPECT_LT(k, 4);
  EXPECT_GT(tet_anisotropy(a, b, c, {0.5, 0.5, 1e-9}), 1e8);
}

// The policy's anisotropy on tetrahedra is the 99th percentile: one needle
// among 200 regular tetrahedra sets the maximum, not the percentile.
TEST(ErrorMetric3, TetAnisotropyPercentileIgnoresTheWorstFew) {
  const double s3 = std::sqrt(3.0), s23 = std::sqrt(2.0 / 3);
  VolumeMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0.5, s3 / 2, 0}, {0.5, s3 / 6, s23}, {0.5, s3 / 6, 1e-3}};
  for (int i = 0; i < 200; ++i) m.tetrahedra.push_back({0, 1, 2, 3});
  m.tetrahedra.push_back({0, 1, 2, 4});
  const TetAnisotropy a = tet_anisotropy_stats(m);
  EXPECT_NEAR(a.p99, 1, 1e-9);
  EXPECT_GT(a.max, 100);
  EXPECT_DOUBLE_EQ(a.max, max_tet_anisotropy(m));
  const VolumeMesh box = structured_box(2, 2, 2, {0, 1, 0, 1, 0, 1});
  const TetAnisotropy b = tet_anisotropy_stats(box);
  EXPECT_NEAR(b.p99, b.max, 1e-12);  // the Kuhn tetrahedra are congruent
}
