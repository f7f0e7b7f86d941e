// The residual estimator on tetrahedra: hand-computed values on one
// tetrahedron (element residual, natural and Neumann faces), zero for an
// exact discrete solution on an unstructured mesh with anisotropic K, the
// sign of the Neumann data, and the rate and a steady effectivity against
// the true H¹ error of a solved problem.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/adapt/estimators3.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/volume_domain.hpp"
#include "coadapt/solver/fe_problem3.hpp"

using namespace coadapt;

namespace {

VolumeMesh reference_tet() {
  VolumeMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.vertex_refs.assign(4, 0);
  m.tetrahedra = {{0, 1, 2, 3}};
  m.tetrahedron_regions = {0};
  m.triangles = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  m.triangle_markers = {1, 2, 3, 4};
  return m;
}

ProblemSpec natural3() {
  ProblemSpec s;
  s.dimension = 3;
  s.dirichlet_markers = "none";
  return s;
}

std::vector<double> at_vertices(const VolumeMesh& m, double (*f)(const Point3&)) {
  std::vector<double> u(m.n_vertices());
  for (int v = 0; v < m.n_vertices(); ++v) u[v] = f(m.points[v]);
  return u;
}

}  // namespace

// u_h = 0, f = 1: only the element residual, ‖1‖² = |K| = 1/6, times
// h_min² = 1/3 (the height onto the slanted face is 1/√3).
TEST(Estimators3, ElementResidualOnTheReferenceTetrahedron) {
  ProblemSpec s = natural3();
  s.rhs = "1";
  const Problem p(s);
  const VolumeMesh m = reference_tet();
  const ErrorEstimate e = residual_estimate3(m, {0, 0, 0, 0}, p);
  ASSERT_EQ(e.cell_squared.size(), 1u);
  EXPECT_NEAR(e.cell_squared[0], 1.0 / 18, 1e-15);
  EXPECT_NEAR(residual_estimate_L2_3(m, e).cell_squared[0], 1.0 / 54, 1e-15);
  // A reaction term: f − c u_h = 1 − 2·1 = −1, the same square.
  s.reaction = "2";
  EXPECT_NEAR(residual_estimate3(m, {1, 1, 1, 1}, Problem(s)).cell_squared[0], 1.0 / 18, 1e-15);
}

// u_h = x, f = 0, natural faces: the flux K∇u·n is −1 on x = 0 (area ½,
// h_F = 1) and 1/√3 on the slanted face (area √3/2, h_F = 1/√3); with
// h_min² = 1/3: (1/3)(½) + (1/3)√3·(1/3)(√3/2) = 1/6 + 1/6.
TEST(Estimators3, FaceJumpsOnTheReferenceTetrahedron) {
  const VolumeMesh m = reference_tet();
  const ErrorEstimate natural = residual_estimate3(m, {0, 1, 0, 0}, Problem(natural3()));
  EXPECT_NEAR(natural.cell_squared[0], 1.0 / 3, 1e-14);
  // The same data given as Neumann on x = 0 (marker 2): only the slanted face is left.
  ProblemSpec s = natural3();
  s.neumann_markers = "2";
  s.neumann_value = "-1";
  EXPECT_NEAR(residual_estimate3(m, {0, 1, 0, 0}, Problem(s)).cell_squared[0], 1.0 / 6, 1e-14);
  // Dirichlet faces carry no jump: Dirichlet on the slanted face (marker 1) too.
  s.dirichlet_markers = "1";
  EXPECT_NEAR(residual_estimate3(m, {0, 1, 0, 0}, Problem(s)).cell_squared[0], 0.0, 1e-15);
  // K = diag(4, 1, 1): the flux on x = 0 is −4, so (1/3)·16·½.
  s = natural3();
  s.diffusion = "4; 0; 0; 1; 0; 1";
  s.dirichlet_markers = "1";
  EXPECT_NEAR(residual_estimate3(m, {0, 1, 0, 0}, Problem(s)).cell_squared[0], 16.0 / 6, 1e-13);
}

// u = 1 + 2x − y + 3z solves −∇·(K∇u) = 0 for any constant K, and is P1:
// no element residual and no jump across any interior face of an
// unstructured mesh; Dirichlet on the whole boundary.
TEST(Estimators3, ZeroForAnExactDiscreteLinearSolution) {
  const VolumeMesh m = initial_volume_mesh("ball(0.5,0.5,0.5,0.5)", ".", 0.2);
  ProblemSpec s;
  s.dimension = 3;
  s.diffusion = "3; 0.5; -0.2; 1; 0.1; 0.2";
  const auto u = at_vertices(m, [](const Point3& x) { return 1 + 2 * x[0] - x[1] + 3 * x[2]; });
  const ErrorEstimate e = residual_estimate3(m, u, Problem(s));
  ASSERT_EQ(static_cast<int>(e.cell_squared.size()), m.n_tetrahedra());
  EXPECT_LT(e.total, 1e-10);
  // Natural faces see the flux K∇u·n ≠ 0.
  s.dirichlet_markers = "none";
  EXPECT_GT(residual_estimate3(m, u, Problem(s)).total, 0.1);
}

// On the cube, u = 1 + 2x: flux −2 on x = 0 (marker 1) and +2 on x = 1
// (marker 2), 0 on the other sides (natural). Neumann data 4x − 2 is that
// flux: no estimate. The opposite sign is an error the estimator sees.
TEST(Estimators3, NeumannDataWithTheOutwardNormal) {
  const VolumeMesh m = structured_box(3, 3, 3, {0, 1, 0, 1, 0, 1});
  const auto u = at_vertices(m, [](const Point3& x) { return 1 + 2 * x[0]; });
  ProblemSpec s = natural3();
  s.neumann_markers = "1, 2";
  s.neumann_value = "4*x - 2";
  EXPECT_LT(residual_estimate3(m, u, Problem(s)).total, 1e-12);
  s.neumann_value = "2 - 4*x";
  // Jump 4 on two unit sides, h_min²/h_F summed: a clear nonzero value.
  EXPECT_GT(residual_estimate3(m, u, Problem(s)).total, 0.5);
}

// u = sin πx sin πy sin πz solved with P1 on Kuhn cubes of side 1/n: the
// estimate falls like h (N^{−1/3}) as the H¹ error does, and its
// effectivity stays put between the levels (a reliable and efficient
// estimator has effectivity bounded above and below).
TEST(Estimators3, RateAndEffectivityOfASolvedProblem) {
  ProblemSpec s;
  s.dimension = 3;
  s.rhs = "3*pi^2*sin(pi*x)*sin(pi*y)*sin(pi*z)";
  s.exact_solution = "sin(pi*x)*sin(pi*y)*sin(pi*z)";
  s.exact_gradient =
      "pi*cos(pi*x)*sin(pi*y)*sin(pi*z); pi*sin(pi*x)*cos(pi*y)*sin(pi*z); "
      "pi*sin(pi*x)*sin(pi*y)*cos(pi*z)";
  const Problem p(s);
  LinearSolverOptions direct;
  direct.type = SolverType::Direct;
  std::vector<double> eta, effectivity;
  for (const int n : {6, 12}) {
    const VolumeMesh m = structured_box(n, n, n, {0, 1, 0, 1, 0, 1});
    FeProblem3 fe(m, p);
    fe.assemble();
    ASSERT_TRUE(fe.solve(direct).converged());
    const ErrorEstimate e = residual_estimate3(m, fe.vertex_values(), p);
    eta.push_back(e.total);
    effectivity.push_back(e.total / fe.errors().H1);
  }
  EXPECT_NEAR(eta[0] / eta[1], 2.0, 0.25);
  for (const double x : effectivity) {
    EXPECT_GT(x, 0.5);
    EXPECT_LT(x, 10);
  }
  EXPECT_NEAR(effectivity[1] / effectivity[0], 1.0, 0.1);
}
