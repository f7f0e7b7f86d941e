// The finite-element discretisation: exactness (patch) tests, convergence
// rates against exact solutions, and the data crossing the deal.II seam.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/adapt/study.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/solver/fe_problem.hpp"
#include "coadapt/solver/parameters.hpp"
#include "test_util.hpp"

using namespace coadapt;

namespace {

LinearSolverOptions direct() {
  LinearSolverOptions o;
  o.type = SolverType::Direct;
  return o;
}

StudyReport study(const std::string& name, const std::vector<std::string>& sets) {
  const ProblemFile f = read_problem_file(test::problems_dir() + "/" + name + ".prm", sets);
  StudyOptions o;
  o.write_cycle_files = false;
  return run_uniform_study(f, o);
}

double local_rate(const StudyReport& r, std::size_t k, bool l2) {
  const auto& a = r.cycles[k - 1];
  const auto& b = r.cycles[k];
  return std::log((l2 ? *b.error_L2 : *b.error_H1) / (l2 ? *a.error_L2 : *a.error_H1)) /
         std::log(double(b.n_dofs) / a.n_dofs);
}

}  // namespace

// P1 reproduces a linear solution to round-off on an unstructured mesh, with
// anisotropic K, a reaction term, Dirichlet and Neumann boundaries.
TEST(FePatch, P1ReproducesLinear) {
  const Mesh mesh = triangulate(Domain::lshape(), {0.15});
  ProblemSpec s;
  s.diffusion = "2; 0.5; 1";
  s.reaction = "0.5";
  s.rhs = "0.5*(1 + 2*x - 3*y)";
  s.exact_solution = "1 + 2*x - 3*y";
  s.exact_gradient = "2; -3";
  s.neumann_markers = "2";             // x = 1, n = (1, 0)
  s.neumann_value = "2*2 + 0.5*(-3)";  // K∇u·n
  const Problem problem(s);
  FeProblem fe(mesh, problem, {1});
  fe.assemble();
  EXPECT_EQ(fe.n_dofs(), mesh.n_vertices());
  const SolveReport r = fe.solve(direct());
  ASSERT_TRUE(r.converged());
  const ErrorNorms e = fe.errors();
  EXPECT_LT(e.L2, 1e-12);
  EXPECT_LT(e.H1, 1e-11);
  // The vertex values are the mesh's vertices (numbering kept across the seam).
  const auto u = fe.vertex_values();
  for (int v = 0; v < mesh.n_vertices(); ++v)
    ASSERT_NEAR(u[v], 1 + 2 * mesh.points[v][0] - 3 * mesh.points[v][1], 1e-11) << "vertex " << v;
}

TEST(FePatch, P2ReproducesQuadratic) {
  const Mesh mesh = triangulate(Domain::rectangle_with_hole(0, 1, 0, 1, 0.3, 0.5, 0.4, 0.7), {0.2});
  ProblemSpec s;
  s.diffusion = "2; 0.5; 1";
  s.reaction = "1";
  s.exact_solution = "x^2 + x*y - 0.5*y^2 + x - 1";
  s.exact_gradient = "2*x + y + 1; x - y";
  s.rhs = "-4 + (x^2 + x*y - 0.5*y^2 + x - 1)";
  s.neumann_markers = "2";
  s.neumann_value = "6.5 + 1.5*y";
  const Problem problem(s);
  FeProblem fe(mesh, problem, {2});
  fe.assemble();
  EXPECT_GT(fe.n_dofs(), mesh.n_vertices());
  ASSERT_TRUE(fe.solve(direct()).converged());
  const ErrorNorms e = fe.errors();
  EXPECT_LT(e.L2, 1e-11);
  EXPECT_LT(e.H1, 1e-10);
  // P1 cannot: the same problem has a visible error.
  FeProblem p1(mesh, problem, {1});
  p1.assemble();
  p1.solve(direct());
  EXPECT_GT(p1.errors().L2, 1e-4);
}

// The warm start: the exact solution, in the FE space (linear for P1,
// quadratic for P2), as the initial guess leaves nothing to iterate on; the
// guess is the function at every degree of freedom (vertices, P2 edge midpoints).
TEST(FePatch, InitialGuessOfAnFeFunctionNeedsNoIterations) {
  const Mesh mesh = triangulate(Domain::lshape(), {0.1});
  for (const int degree : {1, 2}) {
    ProblemSpec s;
    s.diffusion = "2; 0.5; 1";
    s.exact_solution = degree == 1 ? "1 + 2*x - 3*y" : "x^2 + x*y - 0.5*y^2 + x - 1";
    s.rhs = degree == 1 ? "0" : "-4";
    const Problem problem(s);
    const auto exact = [&](const Point2& p) {
      const double x = p[0], y = p[1];
      return degree == 1 ? 1 + 2 * x - 3 * y : x * x + x * y - 0.5 * y * y + x - 1;
    };
    FeProblem cold(mesh, problem, {degree});
    cold.assemble();
    const SolveReport rc = cold.solve(LinearSolverOptions{});
    ASSERT_TRUE(rc.converged());
    EXPECT_GT(rc.iterations, 3) << "P" << degree;
    FeProblem warm(mesh, problem, {degree});
    warm.assemble();
    warm.set_initial_guess(exact);
    const SolveReport rw = warm.solve(LinearSolverOptions{});
    ASSERT_TRUE(rw.converged());
    EXPECT_LE(rw.iterations, 1) << "P" << degree;
    EXPECT_LT(warm.errors().H1, 1e-9) << "P" << degree;
  }
}

TEST(FePatch, StiffnessMatrixProperties) {
  // Pure Neumann, no reaction: constants are in the null space (libigl's test).
  const Mesh mesh = triangulate(Domain::lshape(), {0.2});
  ProblemSpec s;
  s.dirichlet_markers = "none";
  s.diffusion = "1+x^2; 0.3; 2";
  const Problem problem(s);
  FeProblem fe(mesh, problem, {2});
  fe.assemble();
  const CsrMatrix& A = fe.matrix();
  std::vector<double> ones(A.n_rows, 1.0), y;
  A.multiply(ones, y);
  for (const double v : y) ASSERT_NEAR(v, 0.0, 1e-11);
  // Symmetric.
  for (int i = 0; i < A.n_rows; ++i)
    for (int k = A.row_ptr[i]; k < A.row_ptr[i + 1]; ++k) {
      const int j = A.col_idx[k];
      const auto* b = &A.col_idx[A.row_ptr[j]];
      const auto* e = &A.col_idx[A.row_ptr[j + 1]];
      const auto it = std::lower_bound(b, e, i);
      ASSERT_TRUE(it != e && *it == i);
      ASSERT_NEAR(A.values[A.row_ptr[j] + (it - b)], A.values[k], 1e-13);
    }
}

TEST(FeRates, VariableAnisotropicP1) {
  const auto r = study("variable-aniso", {"Adaptation/cycles=5"});
  EXPECT_GE(study_rate(r, "error_L2"), -1.05);
  EXPECT_LE(study_rate(r, "error_L2"), -0.95);
  EXPECT_GE(study_rate(r, "error_H1"), -0.55);
  EXPECT_LE(study_rate(r, "error_H1"), -0.45);
}

TEST(FeRates, VariableAnisotropicP2) {
  const auto r = study("variable-aniso", {"Adaptation/cycles=4", "Discretization/degree=2"});
  EXPECT_GE(study_rate(r, "error_L2"), -1.55);
  EXPECT_LE(study_rate(r, "error_L2"), -1.45);
  EXPECT_GE(study_rate(r, "error_H1"), -1.05);
  EXPECT_LE(study_rate(r, "error_H1"), -0.95);
}

TEST(FeRates, SmoothAnisoP1) {
  const auto r = study("smooth-aniso", {"Adaptation/cycles=5"});
  EXPECT_GE(study_rate(r, "error_H1"), -0.55);
  EXPECT_LE(study_rate(r, "error_H1"), -0.45);
  // With ε = 1e-3 the L² rate is pre-asymptotic at these sizes (the duality
  // constant grows like 1/ε): the local rate steepens towards −1 cycle by
  // cycle (measured −0.69, −0.76, −0.84, −0.92 up to 1M DoFs) but does not
  // reach it within CI sizes. Check the trend and the bound.
  const double r3 = local_rate(r, 3, true), r4 = local_rate(r, 4, true);
  EXPECT_LT(r4, r3 - 0.03);
  EXPECT_LT(r4, -0.7);
  EXPECT_GT(r4, -1.05);
}

TEST(FeRates, SmoothAnisoP2) {
  const auto r = study("smooth-aniso", {"Adaptation/cycles=5", "Discretization/degree=2"});
  EXPECT_GE(study_rate(r, "error_L2"), -1.55);
  EXPECT_LE(study_rate(r, "error_L2"), -1.45);
  EXPECT_GE(study_rate(r, "error_H1"), -1.05);
  EXPECT_LE(study_rate(r, "error_H1"), -0.95);
}

// A curved domain: the disc's boundary vertices on the circle (the mesher and
// uniform refinement put them there) and a degree-2 mapping of the boundary
// elements keep P2 at its rates; straight-sided triangles would leave an
// O(h²) geometry error in H¹ (rate −0.5 in the DoFs).
TEST(FeRates, DiscP2WithItsCurvedMapping) {
  const auto r = study("disc-p2", {"Adaptation/cycles=4"});
  EXPECT_LE(study_rate(r, "error_L2"), -1.45);
  EXPECT_GE(study_rate(r, "error_L2"), -1.6);
  EXPECT_LE(study_rate(r, "error_H1"), -0.95);
  EXPECT_GE(study_rate(r, "error_H1"), -1.05);
}

TEST(FeRates, LshapeSingularRateUnderUniformRefinement) {
  // Uniform refinement cannot beat the corner singularity: H1 slope ≈ −1/3.
  const auto r = study("lshape", {"Adaptation/cycles=4"});
  EXPECT_NEAR(study_rate(r, "error_H1", 1), -1.0 / 3.0, 0.03);
}

// The energy-norm error ‖K^{1/2}∇(u − u_h)‖ is the H¹ seminorm error for
// K = I, √c times it for K = c·I, and between √λ_min and √λ_max times it
// for an anisotropic K.
TEST(FeErrors, EnergyNormWeightsTheGradientErrorByK) {
  const Mesh mesh = triangulate(Domain::lshape(), {0.1});
  auto errors = [&](const std::string& k, const std::string& rhs) {
    ProblemSpec s;
    s.diffusion = k;
    s.rhs = rhs;
    s.exact_solution = "sin(pi*x)*sin(pi*y)";
    s.exact_gradient = "pi*cos(pi*x)*sin(pi*y); pi*sin(pi*x)*cos(pi*y)";
    const Problem problem(s);
    FeProblem fe(mesh, problem, {1});
    fe.assemble();
    EXPECT_TRUE(fe.solve(direct()).converged());
    return fe.errors();
  };
  const ErrorNorms one = errors("1", "2*pi^2*sin(pi*x)*sin(pi*y)");
  EXPECT_GT(one.H1, 1e-3);
  EXPECT_NEAR(one.energy, one.H1, 1e-12 * one.H1);
  const ErrorNorms four = errors("4", "8*pi^2*sin(pi*x)*sin(pi*y)");
  EXPECT_NEAR(four.energy, 2 * four.H1, 1e-12 * four.H1);
  EXPECT_NEAR(four.H1, one.H1, 1e-9 * one.H1);  // the same u_h: K scales the system
  // K = (2, 0.5; 0.5, 1): eigenvalues (3 ± √2)/2.
  const ErrorNorms aniso =
      errors("2; 0.5; 1", "pi^2*3*sin(pi*x)*sin(pi*y) - 2*pi^2*0.5*cos(pi*x)*cos(pi*y)");
  const double lmin = (3 - std::sqrt(2.0)) / 2, lmax = (3 + std::sqrt(2.0)) / 2;
  EXPECT_GT(aniso.energy, std::sqrt(lmin) * aniso.H1 * (1 + 1e-3));
  EXPECT_LT(aniso.energy, std::sqrt(lmax) * aniso.H1 * (1 - 1e-3));
}

TEST(FeProblem, RejectsBadInput) {
  const Mesh mesh = triangulate(Domain::rectangle(0, 1, 0, 1), {0.5});
  ProblemSpec s;
  const Problem problem(s);
  EXPECT_INPUT_ERROR(FeProblem(mesh, problem, {3}), "Discretization/degree = 3 is not supported");
  ProblemSpec m;
  m.dirichlet_markers = "1, 9";
  const Problem pm(m);
  EXPECT_INPUT_ERROR(FeProblem(mesh, pm, {1}), "the mesh has no boundary marker 9");
  ProblemSpec nan;
  nan.rhs = "x < 0.5 ? 1 : sqrt(-1)";
  const Problem pn(nan);
  FeProblem fe(mesh, pn, {1});
  EXPECT_INPUT_ERROR(fe.assemble(), "Problem/rhs");
}
