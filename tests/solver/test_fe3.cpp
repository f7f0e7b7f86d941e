// Tetrahedral finite elements: patch tests on unstructured meshes, rates
// against exact solutions, the regular 1→8 refinement, and bad 3D input.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/adapt/study.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/tetmesh.hpp"
#include "coadapt/mesh/volume_domain.hpp"
#include "coadapt/solver/fe_problem3.hpp"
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

/// An unstructured mesh of the unit ball (tetmesh, CVDT): patch tests on
/// it see every orientation of element, not the six of a Kuhn cube.
const VolumeMesh& ball_mesh() {
  static const VolumeMesh m = initial_volume_mesh("ball(0.5,0.5,0.5,0.5)", ".", 0.18);
  return m;
}

ProblemSpec spec3() {
  ProblemSpec s;
  s.dimension = 3;
  return s;
}

}  // namespace

TEST(VolumeDomain, StructuredBoxIsValidAndMarked) {
  const VolumeMesh m = structured_box(3, 2, 4, {0, 3, -1, 1, 0, 2});
  ASSERT_TRUE(m.check().ok) << m.check().message;
  EXPECT_EQ(m.n_vertices(), 4 * 3 * 5);
  EXPECT_EQ(m.n_tetrahedra(), 6 * 3 * 2 * 4);
  EXPECT_NEAR(m.volume(), 3 * 2 * 2, 1e-12);
  // Two triangles per boundary square, each side with its marker.
  std::map<int, int> per_marker;
  for (const int k : m.triangle_markers) ++per_marker[k];
  EXPECT_EQ(per_marker[1], 2 * 2 * 4);
  EXPECT_EQ(per_marker[2], 2 * 2 * 4);
  EXPECT_EQ(per_marker[3], 2 * 3 * 4);
  EXPECT_EQ(per_marker[5], 2 * 3 * 2);
  EXPECT_EQ(per_marker[6], 2 * 3 * 2);
  EXPECT_EQ(m.n_triangles(), 2 * (2 * 2 * 4 + 2 * 3 * 4 + 2 * 3 * 2));
}

TEST(VolumeDomain, RegularRefinementKeepsVolumeMarkersAndShapes) {
  const VolumeMesh& coarse = ball_mesh();
  const VolumeMesh fine = refine_uniform(coarse);
  ASSERT_TRUE(fine.check().ok) << fine.check().message;
  EXPECT_EQ(fine.n_tetrahedra(), 8 * coarse.n_tetrahedra());
  EXPECT_EQ(fine.n_triangles(), 4 * coarse.n_triangles());
  EXPECT_NEAR(fine.volume(), coarse.volume(), 1e-12 * coarse.volume());
  // Shortest-diagonal octahedra: the shapes do not degrade under repetition.
  const VolumeMesh finer = refine_uniform(fine);
  ASSERT_TRUE(finer.check().ok);
  const double q0 = tet_quality(coarse).mean_ratio_min, q2 = tet_quality(finer).mean_ratio_min;
  EXPECT_GT(q2, 0.35 * q0);
  // Markers: every fine boundary triangle lies in a coarse one of its marker.
  std::map<int, int> coarse_count, fine_count;
  for (const int k : coarse.triangle_markers) ++coarse_count[k];
  for (const int k : fine.triangle_markers) ++fine_count[k];
  for (const auto& [k, n] : coarse_count) EXPECT_EQ(fine_count[k], 4 * n);
}

TEST(VolumeDomain, BallBoundaryPointsStayOnTheSphere) {
  const auto sphere = boundary_sphere("ball(0.5,0.5,0.5,0.5)");
  ASSERT_TRUE(sphere.has_value());
  const VolumeMesh fine = refine_uniform(ball_mesh(), sphere);
  ASSERT_TRUE(fine.check().ok);
  const double pi = std::acos(-1.0);
  // Vertices of the boundary triangles: on the sphere (the mesher's facet
  // points were moved onto it), so the volume tends to the ball's.
  double worst = 0;
  for (const auto& t : fine.triangles)
    for (const int v : t) {
      const auto& p = fine.points[v];
      const double r = std::sqrt((p[0] - 0.5) * (p[0] - 0.5) + (p[1] - 0.5) * (p[1] - 0.5) +
                                 (p[2] - 0.5) * (p[2] - 0.5));
      worst = std::max(worst, std::abs(r - 0.5));
    }
  EXPECT_LT(worst, 1e-12);
  EXPECT_NEAR(fine.volume(), 4.0 / 3 * pi / 8, 0.01);
}

// P1 reproduces a linear solution to round-off on an unstructured tetrahedral
// mesh, with a full anisotropic K, a reaction term, Dirichlet and Neumann data.
TEST(FePatch3, P1ReproducesLinear) {
  const VolumeMesh& mesh = ball_mesh();
  ProblemSpec s = spec3();
  s.diffusion = "2; 0.5; 0.1; 1; -0.2; 1.5";
  s.reaction = "0.5";
  s.exact_solution = "1 + 2*x - 3*y + 0.5*z";
  s.exact_gradient = "2; -3; 0.5";
  s.rhs = "0.5*(1 + 2*x - 3*y + 0.5*z)";
  const Problem problem(s);
  FeProblem3 fe(mesh, problem, {1});
  fe.assemble();
  EXPECT_EQ(fe.n_dofs(), mesh.n_vertices());
  ASSERT_TRUE(fe.solve(direct()).converged());
  const ErrorNorms e = fe.errors();
  EXPECT_LT(e.L2, 1e-12);
  EXPECT_LT(e.H1, 1e-11);
  const auto u = fe.vertex_values();
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    const auto& p = mesh.points[v];
    ASSERT_NEAR(u[v], 1 + 2 * p[0] - 3 * p[1] + 0.5 * p[2], 1e-11) << "vertex " << v;
  }
}

TEST(FePatch3, P1ReproducesLinearWithNeumannFaces) {
  const VolumeMesh mesh = structured_box(3, 4, 3, {0, 1, 0, 1, 0, 1});
  ProblemSpec s = spec3();
  s.diffusion = "2; 0.5; 0.1; 1; -0.2; 1.5";
  s.exact_solution = "1 + 2*x - 3*y + 0.5*z";
  s.rhs = "0";
  // x = 1 (marker 2, n = e_x): K∇u·n = K11 ux + K12 uy + K13 uz; z = 0
  // (marker 5, n = −e_z): −(K13 ux + K23 uy + K33 uz).
  s.neumann_markers = "2, 5";
  s.neumann_value = "z < 1e-12 ? -(0.1*2 - 0.2*(-3) + 1.5*0.5) : 2*2 + 0.5*(-3) + 0.1*0.5";
  const Problem problem(s);
  FeProblem3 fe(mesh, problem, {1});
  fe.assemble();
  ASSERT_TRUE(fe.solve(direct()).converged());
  EXPECT_LT(fe.errors().H1, 1e-11);
}

TEST(FePatch3, P2ReproducesQuadratic) {
  const VolumeMesh& mesh = ball_mesh();
  ProblemSpec s = spec3();
  s.diffusion = "2; 0.5; 0.1; 1; -0.2; 1.5";
  s.reaction = "1";
  // u = x² + xy − ½y² + yz + z² + x − 1: −∇·(K∇u) = −(2K11 + 2K12 − K22 + 2K23 + 2K33).
  s.exact_solution = "x^2 + x*y - 0.5*y^2 + y*z + z^2 + x - 1";
  s.exact_gradient = "2*x + y + 1; x - y + z; y + 2*z";
  s.rhs = "-(4 + 1 - 1 - 0.4 + 3) + (x^2 + x*y - 0.5*y^2 + y*z + z^2 + x - 1)";
  const Problem problem(s);
  FeProblem3 fe(mesh, problem, {2});
  fe.assemble();
  EXPECT_GT(fe.n_dofs(), 4 * mesh.n_vertices());
  ASSERT_TRUE(fe.solve(direct()).converged());
  const ErrorNorms e = fe.errors();
  EXPECT_LT(e.L2, 1e-11);
  EXPECT_LT(e.H1, 1e-10);
  FeProblem3 p1(mesh, problem, {1});
  p1.assemble();
  p1.solve(direct());
  EXPECT_GT(p1.errors().L2, 1e-4);
}

// The warm start: an FE function as the initial guess leaves nothing to do.
TEST(FePatch3, InitialGuessOfAnFeFunctionNeedsNoIterations) {
  const VolumeMesh& mesh = ball_mesh();
  ProblemSpec s = spec3();
  s.exact_solution = "x^2 - y*z + x";
  s.rhs = "-2";
  const Problem problem(s);
  FeProblem3 warm(mesh, problem, {2});
  warm.assemble();
  warm.set_initial_guess([](const Point3& p) { return p[0] * p[0] - p[1] * p[2] + p[0]; });
  const SolveReport r = warm.solve(LinearSolverOptions{});
  ASSERT_TRUE(r.converged());
  EXPECT_LE(r.iterations, 1);
  EXPECT_LT(warm.errors().H1, 1e-9);
}

TEST(FePatch3, StiffnessMatrixIsSymmetricWithConstantsInItsKernel) {
  const VolumeMesh& mesh = ball_mesh();
  ProblemSpec s = spec3();
  s.dirichlet_markers = "none";
  s.diffusion = "1 + x^2; 0.3; 0; 2; 0.1*z; 1";
  const Problem problem(s);
  for (const int degree : {1, 2}) {
    FeProblem3 fe(mesh, problem, {degree});
    fe.assemble();
    const CsrMatrix& A = fe.matrix();
    std::vector<double> ones(A.n_rows, 1.0), y;
    A.multiply(ones, y);
    for (const double v : y) ASSERT_NEAR(v, 0.0, 1e-11) << "P" << degree;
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
}

// Rates vs DoFs under 1→8 refinement: P1 L² −2/3, H¹ −1/3; P2 one order higher.
TEST(FeRates3, PoissonP1) {
  const auto r = study("poisson-3d", {"Adaptation/cycles=4"});
  EXPECT_EQ(r.dimension, 3);
  EXPECT_GE(study_rate(r, "error_L2"), -0.72);
  EXPECT_LE(study_rate(r, "error_L2"), -0.62);
  EXPECT_GE(study_rate(r, "error_H1"), -0.38);
  EXPECT_LE(study_rate(r, "error_H1"), -0.30);
  for (const auto& c : r.cycles) {
    EXPECT_TRUE(c.solver.converged());
    EXPECT_LE(c.solver.iterations, 20);
  }
  // The ZZ estimate (recovered gradient) is asymptotically exact for smooth u.
  ASSERT_TRUE(r.cycles.back().effectivity.has_value());
  EXPECT_NEAR(*r.cycles.back().effectivity, 1.0, 0.05);
}

TEST(FeRates3, PoissonP2) {
  const auto r = study("poisson-3d", {"Adaptation/cycles=3", "Discretization/degree=2"});
  EXPECT_GE(study_rate(r, "error_L2"), -1.1);
  EXPECT_LE(study_rate(r, "error_L2"), -0.95);
  EXPECT_GE(study_rate(r, "error_H1"), -0.72);
  EXPECT_LE(study_rate(r, "error_H1"), -0.62);
}

TEST(FeRates3, RotatedAnisotropicP1) {
  const auto r = study("aniso-3d", {"Adaptation/cycles=4"});
  EXPECT_GE(study_rate(r, "error_H1"), -0.38);
  EXPECT_LE(study_rate(r, "error_H1"), -0.30);
  EXPECT_GE(study_rate(r, "error_L2"), -0.78);
  EXPECT_LE(study_rate(r, "error_L2"), -0.60);
  // K ≠ I: the energy error is reported beside the H¹ one and differs.
  EXPECT_LT(*r.cycles.back().error_energy, 0.6 * *r.cycles.back().error_H1);
}

TEST(FeRates3, BallWithItsBoundaryOnTheSphere) {
  const auto r = study("ball-3d", {"Adaptation/cycles=3"});
  EXPECT_GE(study_rate(r, "error_H1"), -0.40);
  EXPECT_LE(study_rate(r, "error_H1"), -0.30);
  EXPECT_LE(study_rate(r, "error_L2"), -0.62);
}

TEST(FeInput3, NonSpdDiffusionNamesThePoint) {
  ProblemSpec s = spec3();
  s.diffusion = "1; 0; 0; 1; 0; x - 0.5";  // K33 < 0 for x < 0.5
  const Problem problem(s);
  FeProblem3 fe(ball_mesh(), problem, {1});
  try {
    fe.assemble();
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("not symmetric positive definite at ("), std::string::npos) << m;
    EXPECT_NE(m.find("Problem/diffusion"), std::string::npos) << m;
  }
}

TEST(FeInput3, ProblemFileDimensionFollowsTheDomain) {
  const ProblemFile f = parse_problem_text(
      "subsection Problem\n set domain = box(0,2,0,1,0,1)\n set rhs = z\nend\n", "t");
  EXPECT_EQ(f.problem.dimension, 3);
  // The 3D AMG threshold, unless the file or an override sets one.
  EXPECT_EQ(f.solver.amg.strong_threshold, AmgOptions::strong_threshold_3d);
  EXPECT_EQ(parse_problem_text("subsection Problem\n set domain = box(0,2,0,1,0,1)\nend\n", "t",
                               {"Solver/amg strong threshold=0.3"})
                .solver.amg.strong_threshold,
            0.3);
  EXPECT_EQ(parse_problem_text("subsection Problem\n set domain = lshape\nend\n", "t")
                .solver.amg.strong_threshold,
            AmgOptions{}.strong_threshold);
  // A 2D tensor, a 2D gradient and a bad box are errors naming the key.
  const auto message = [](const std::string& problem) {
    try {
      parse_problem_text("subsection Problem\n" + problem + "end\n", "t");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(" set domain = box(0,1,0,1,0,1)\n set diffusion = 1; 0; 1\n")
                .find("K11; K12; K13; K22; K23; K33"),
            std::string::npos);
  EXPECT_NE(message(" set domain = box(0,1,0,1,0,1)\n set exact solution = x\n set exact "
                    "gradient = 1; 0\n")
                .find("'ux; uy; uz'"),
            std::string::npos);
  EXPECT_NE(message(" set domain = box(0,1,1,0,0,1)\n").find("y0 = 1 must be below y1 = 0"),
            std::string::npos);
  EXPECT_NE(message(" set domain = ball(0,0,0)\n").find("expected 4 numbers"), std::string::npos);
  // z is not a coordinate of a 2D problem.
  EXPECT_NE(message(" set domain = square(0,1,0,1)\n set rhs = z\n").find("z"), std::string::npos);
  EXPECT_NE(message(" set domain = missing.off\n").find("no such file"), std::string::npos);
}
