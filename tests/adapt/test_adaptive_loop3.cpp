// The 3D loop: Fichera's corner adapted with P1 converges at the optimal H¹
// rate, with a ZZ effectivity near 1 and vertex counts on target; the
// co-adapted loop beside the error-only one on rotated anisotropic
// diffusion; a short regression table of the loop.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/adapt/adaptive_loop.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/solver/parameters.hpp"
#include "test_util.hpp"

using namespace coadapt;

TEST(Loop3, FicheraAdaptsAtTheOptimalRate) {
  const ProblemFile f = read_problem_file(
      test::problems_dir() + "/fichera.prm",
      {"Adaptation/cycles=5", "Adaptation/initial complexity=2000", "Output/vtu=false"});
  StudyOptions o;
  o.write_cycle_files = false;
  const StudyReport r = run_adaptive_study(f, o);
  ASSERT_EQ(r.cycles.size(), 5u);
  EXPECT_EQ(r.dimension, 3);
  // H¹ against DoFs over the adapted cycles: optimal −1/3 (measured −0.42;
  // the bar is −0.30 over the last four).
  EXPECT_LE(study_rate(r, "error_H1", 1), -0.30);
  for (const auto& c : r.cycles) {
    SCOPED_TRACE(c.cycle);
    ASSERT_TRUE(c.effectivity.has_value());
    EXPECT_GE(*c.effectivity, 0.7);
    EXPECT_LE(*c.effectivity, 1.4);
    EXPECT_TRUE(c.solver.converged());
    EXPECT_LE(c.solver.iterations, 20);
    // The co-adapted loop (the default): the policy's decision, logged.
    EXPECT_NE(c.decision, "error-only");
    EXPECT_FALSE(c.decision.empty());
  }
  // Counts: the request is corrected by what the last remesh delivered.
  for (int k = 2; k < 5; ++k) {
    const double target = 2000 * std::pow(2.0, k - 1);
    EXPECT_NEAR(r.cycles[k].n_vertices / target, 1.0, 0.15) << k;
    EXPECT_GT(*r.cycles[k].mesh_quality.unit_edge_fraction, 0.85) << k;
  }
  // The regression table: errors fall every cycle.
  for (int k = 1; k < 5; ++k) EXPECT_LT(*r.cycles[k].error_H1, *r.cycles[k - 1].error_H1);
}

TEST(Loop3, P2IsRefusedWithAMessage) {
  const ProblemFile f =
      read_problem_file(test::problems_dir() + "/poisson-3d.prm", {"Discretization/degree=2"});
  StudyOptions o;
  o.write_cycle_files = false;
  try {
    run_adaptive_study(f, o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("P1 for now"), std::string::npos) << e.what();
  }
}

// Rotated anisotropic diffusion (K of anisotropy 100 along the diagonal):
// the co-adapted loop and the fair error-only one interleaved. Both keep
// warm starts and the balanced stop; the co-adapted one keeps within 10 %
// of error-only's errors and 20 AMG iterations a cycle, the policy's steps
// logged, and each cycle's M-matrix rows and element anisotropy recorded.
TEST(Loop3, CoadaptedBesideTheFairErrorOnlyLoopOnRotatedDiffusion) {
  const std::vector<std::string> sets{"Adaptation/cycles=4", "Output/vtu=false",
                                      "Problem/solution bounds=0, 1"};
  const ProblemFile co = read_problem_file(test::problems_dir() + "/aniso-3d.prm", sets);
  std::vector<std::string> eo_sets = sets;
  eo_sets.push_back("Co-adaptation/enabled=false");
  const ProblemFile eo = read_problem_file(test::problems_dir() + "/aniso-3d.prm", eo_sets);
  StudyOptions o;
  o.write_cycle_files = false;
  const auto [c, e] = run_adaptive_comparison(co, o, eo, o);
  ASSERT_EQ(c.cycles.size(), 4u);
  ASSERT_EQ(e.cycles.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    SCOPED_TRACE(k);
    const CycleRecord& x = c.cycles[k];
    const CycleRecord& y = e.cycles[k];
    EXPECT_EQ(y.decision, "error-only");
    EXPECT_NE(x.decision, "error-only");
    ASSERT_TRUE(x.policy.has_value());
    EXPECT_TRUE(x.policy->iterations.has_value());
    EXPECT_LE(x.solver.iterations, 20);
    EXPECT_TRUE(x.solver.converged());
    EXPECT_GE(x.mesh_quality.anisotropy_max, 1);
    EXPECT_TRUE(x.diagnostics.positive_offdiagonal_rows.has_value());
    // The discrete solution's range against the bounds, in both loops (P1
    // on this K is no M-matrix: u_h overshoots 1 by up to 2 %).
    ASSERT_TRUE(x.diagnostics.bound_violations.has_value());
    ASSERT_TRUE(y.diagnostics.bound_violations.has_value());
    EXPECT_EQ(*x.diagnostics.bound_violations > 0,
              *x.diagnostics.u_h_max > 1 + 1e-9 || *x.diagnostics.u_h_min < -1e-9);
    EXPECT_LT(*x.diagnostics.u_h_max, 1.05);
    EXPECT_GT(x.mesh_quality.quality_min, 0.1);
    // The fair baseline: the balanced stop in both loops after cycle 0.
    EXPECT_EQ(x.diagnostics.stopping_energy_tolerance.has_value(), k > 0);
    EXPECT_EQ(y.diagnostics.stopping_energy_tolerance.has_value(), k > 0);
  }
  EXPECT_LE(*c.cycles[3].error_L2 / *e.cycles[3].error_L2, 1.10);
  EXPECT_LE(*c.cycles[3].error_H1 / *e.cycles[3].error_H1, 1.10);
  EXPECT_NEAR(c.cycles[3].n_vertices, e.cycles[3].n_vertices, 0.1 * e.cycles[3].n_vertices);
  EXPECT_LT(*c.cycles[3].error_L2, *c.cycles[0].error_L2 / 4);
}

// Estimator grading on tetrahedra: at Fichera's re-entrant vertex the
// interpolation indicators (L²) peak, the graded metric refines there, and the next mesh's H¹
// error is lower at the same vertex count (measured 0.184 against 0.197).
TEST(Loop3, EstimatorGradingRefinesWhereTheIndicatorsPeak) {
  std::vector<std::string> sets{"Adaptation/cycles=2", "Adaptation/initial complexity=2000",
                                "Output/vtu=false", "Co-adaptation/enabled=false"};
  StudyOptions o;
  o.write_cycle_files = false;
  sets.push_back("Adaptation/estimator grading=true");
  const StudyReport graded =
      run_adaptive_study(read_problem_file(test::problems_dir() + "/fichera.prm", sets), o);
  sets.back() = "Adaptation/estimator grading=false";
  const StudyReport plain =
      run_adaptive_study(read_problem_file(test::problems_dir() + "/fichera.prm", sets), o);
  ASSERT_EQ(graded.cycles.size(), 2u);
  EXPECT_EQ(*graded.cycles[0].error_H1, *plain.cycles[0].error_H1);
  EXPECT_NEAR(graded.cycles[1].n_vertices, plain.cycles[1].n_vertices,
              0.05 * plain.cycles[1].n_vertices);
  EXPECT_LT(*graded.cycles[1].error_H1, 0.97 * *plain.cycles[1].error_H1);
}

// The H¹ loop on Fichera's corner: the counts stay on target (graded by
// ZZ, which underestimates at the corner, the metric there outran the
// remesher, which delivered 8× its target at cycle 4 and a quarter of it at
// cycle 5; in H¹ the loop no longer grades), the H¹ error falls at the
// optimal rate, and `Adaptation/estimator = residual` reports the residual
// estimate beside ZZ, each with its effectivity.
TEST(Loop3, H1LoopKeepsItsCountsAndReportsBothEstimates) {
  const ProblemFile f = read_problem_file(
      test::problems_dir() + "/fichera.prm",
      {"Adaptation/cycles=5", "Adaptation/initial complexity=2000", "Adaptation/norm=H1",
       "Adaptation/estimator=residual", "Output/vtu=false", "Co-adaptation/enabled=false"});
  StudyOptions o;
  o.write_cycle_files = false;
  const StudyReport r = run_adaptive_study(f, o);
  ASSERT_EQ(r.cycles.size(), 5u);
  for (int k = 1; k < 5; ++k) {
    SCOPED_TRACE(k);
    const CycleRecord& c = r.cycles[k];
    EXPECT_NEAR(c.n_vertices / (2000 * std::pow(2.0, k - 1)), 1.0, 0.2);
    EXPECT_LT(*c.error_H1, *r.cycles[k - 1].error_H1);
    const auto& d = c.diagnostics;
    ASSERT_TRUE(d.estimate_residual && d.estimate_zz && d.effectivity_residual);
    EXPECT_EQ(*c.estimate, *d.estimate_residual);
    EXPECT_NEAR(*c.effectivity, *d.effectivity_residual, 1e-12);
    EXPECT_GT(*d.estimate_residual, *d.estimate_zz);
    EXPECT_GT(*d.effectivity_residual, 1.0);
    EXPECT_LT(*d.effectivity_residual, 10.0);
    EXPECT_GT(*d.effectivity_zz, 0.7);
    EXPECT_LT(*d.effectivity_zz, 1.4);
  }
  EXPECT_LE(study_rate(r, "error_H1", 1), -0.30);
}

// A layer 25 times thinner than the initial mesh's tetrahedra: the first
// metric's complexity, integrated on that mesh, misses what the remesher
// makes of it by more than 25 %, so the cycle remeshes once more with the
// metric rescaled and then meets its target exactly.
TEST(Loop3, ACountFarOffIsRemeshedOnceMore) {
  const ProblemFile f = read_problem_file(test::problems_dir() + "/boundary-layer-3d.prm",
                                          {"Adaptation/cycles=2", "Problem/constants=delta=1e-2",
                                           "Output/vtu=false", "Co-adaptation/enabled=false"});
  StudyOptions o;
  o.write_cycle_files = false;
  const StudyReport r = run_adaptive_study(f, o);
  ASSERT_EQ(r.cycles.size(), 2u);
  const CycleDiagnostics& d = r.cycles[1].diagnostics;
  ASSERT_TRUE(d.count_corrections.has_value());
  EXPECT_EQ(*d.count_corrections, 1);
  ASSERT_TRUE(d.target_vertices.has_value());
  EXPECT_EQ(r.cycles[1].n_vertices, *d.target_vertices);
  EXPECT_FALSE(r.cycles[0].diagnostics.count_corrections.has_value());
}
