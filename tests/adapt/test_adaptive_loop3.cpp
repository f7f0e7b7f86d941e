// The 3D error-driven loop: Fichera's corner adapted with P1 converges at
// the optimal H¹ rate, with a ZZ effectivity near 1 and vertex counts on
// target; a short regression table of the loop.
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
    EXPECT_EQ(c.decision, "error-only");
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
