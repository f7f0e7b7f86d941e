// The co-adaptation loop built on the policy: valid meshes, optimal rates,
// effectivity, the maximum principle, determinism, balanced stopping.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "coadapt/adapt/adaptive_loop.hpp"
#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/adapt/policy.hpp"
#include "coadapt/adapt/recovery.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/solver/parameters.hpp"
#include "test_util.hpp"

using namespace coadapt;

namespace {
ProblemFile suite_problem(const std::string& name, std::vector<std::string> sets) {
  sets.push_back("Output/vtu=false");
  return read_problem_file(test::problems_dir() + "/" + name + ".prm", sets);
}
}  // namespace

TEST(Loop, PoissonAdaptsAtTheOptimalRatesWithAccurateEstimates) {
  const ProblemFile f =
      suite_problem("poisson", {"Adaptation/cycles=6", "Adaptation/initial complexity=200"});
  StudyOptions o;
  o.output_dir = test::temp_dir().string();
  const StudyReport r = run_adaptive_study(f, o);
  ASSERT_EQ(r.cycles.size(), 6u);
  EXPECT_LE(study_rate(r, "error_L2", 1), -0.95);
  EXPECT_LE(study_rate(r, "error_H1", 1), -0.47);
  for (std::size_t k = 3; k < r.cycles.size(); ++k) {
    EXPECT_GE(*r.cycles[k].effectivity, 0.7);
    EXPECT_LE(*r.cycles[k].effectivity, 1.5);
  }
  for (std::size_t k = 1; k < r.cycles.size(); ++k) {
    const double target = 200 * std::pow(2.0, static_cast<double>(k) - 1);
    // The boundary's share of vertices is largest on the smallest mesh.
    EXPECT_NEAR(r.cycles[k].n_vertices, target, (k <= 2 ? 0.25 : 0.08) * target) << "cycle " << k;
    EXPECT_LE(r.cycles[k].solver.iterations, 20);
    EXPECT_FALSE(r.cycles[k].decision.empty());
  }
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(o.output_dir) / "cycle-5.mesh"));
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(o.output_dir) / "convergence.svg"));
}

TEST(Loop, DmpAnisoCoadaptedKeepsTheMaximumPrincipleAndErrorOnlyDoesNot) {
  StudyOptions o;
  o.write_cycle_files = false;
  const std::vector<std::string> sets{"Adaptation/cycles=5", "Adaptation/initial complexity=400"};
  const StudyReport co = run_adaptive_study(suite_problem("dmp-aniso", sets), o);
  auto eo_sets = sets;
  eo_sets.push_back("Co-adaptation/enabled=false");
  const StudyReport eo = run_adaptive_study(suite_problem("dmp-aniso", eo_sets), o);
  int eo_violations = 0, co_iterations = 0, eo_iterations = 0;
  for (std::size_t k = 1; k < co.cycles.size(); ++k) {
    EXPECT_EQ(co.cycles[k].diagnostics.bound_violations.value(), 0) << "cycle " << k;
    EXPECT_GE(co.cycles[k].diagnostics.u_h_min.value(), -1e-9);
    EXPECT_LE(co.cycles[k].diagnostics.u_h_max.value(), 2 + 1e-9);
    EXPECT_EQ(co.cycles[k].diagnostics.positive_offdiagonal.value(), 0) << "cycle " << k;
    // Within the policy's target (15) on every cycle (a cycle with aggressive
    // coarsening may take one more than error-only: cheaper set-up), fewer
    // than error-only over the cycles.
    EXPECT_LE(co.cycles[k].solver.iterations, 15) << "cycle " << k;
    co_iterations += co.cycles[k].solver.iterations;
    eo_iterations += eo.cycles[k].solver.iterations;
    eo_violations += static_cast<int>(eo.cycles[k].diagnostics.bound_violations.value());
  }
  EXPECT_GT(eo_violations, 0) << "error-only meshes violate the maximum principle";
  EXPECT_LT(co_iterations, eo_iterations);
  // The vertices follow the error metric, only the connectivity is K⁻¹'s: at
  // 3.3k vertices the estimate is 1.09× error-only's (1.43× with the K⁻¹
  // shape imposed on the metric, which fails this; on the coarse first
  // cycles both are 1.5–3×).
  EXPECT_LE(*co.cycles.back().estimate, 1.25 * *eo.cycles.back().estimate);
}

// adapt --compare interleaves the two loops cycle by cycle: they share no
// state, so each gives what it gives alone.
TEST(Loop, InterleavedComparisonEqualsSeparateRuns) {
  const std::vector<std::string> sets{"Adaptation/cycles=4", "Adaptation/initial complexity=300"};
  auto eo_sets = sets;
  eo_sets.push_back("Co-adaptation/enabled=false");
  const ProblemFile co = suite_problem("smooth-aniso", sets),
                    eo = suite_problem("smooth-aniso", eo_sets);
  StudyOptions o;
  o.write_cycle_files = false;
  auto untimed = [](StudyReport r) {
    for (auto& c : r.cycles) {
      c.times = {};
      c.solver.setup_s = c.solver.solve_s = 0;
    }
    return to_csv(r);
  };
  const auto [co_i, eo_i] = run_adaptive_comparison(co, o, eo, o);
  const std::string co_csv = untimed(run_adaptive_study(co, o)),
                    eo_csv = untimed(run_adaptive_study(eo, o));
  EXPECT_EQ(untimed(co_i), co_csv);
  EXPECT_EQ(untimed(eo_i), eo_csv);
  EXPECT_NE(co_csv, eo_csv);  // the co-adapted loop does differ
  ASSERT_EQ(co_i.cycles.size(), 4u);
  ASSERT_EQ(eo_i.cycles.size(), 4u);
  EXPECT_EQ(eo_i.cycles[2].decision, "error-only");
}

TEST(Loop, SameInputGivesIdenticalTablesAndMeshes) {
  const ProblemFile f =
      suite_problem("smooth-aniso", {"Adaptation/cycles=4", "Adaptation/initial complexity=300"});
  std::string csv[2], mesh[2];
  for (int run = 0; run < 2; ++run) {
    StudyOptions o;
    o.output_dir = (test::temp_dir() / std::to_string(run)).string();
    std::filesystem::create_directories(o.output_dir);
    StudyReport r = run_adaptive_study(f, o);
    for (auto& c : r.cycles) {  // timings excluded
      c.times = {};
      c.solver.setup_s = c.solver.solve_s = 0;
    }
    csv[run] = to_csv(r);
    std::ifstream in(std::filesystem::path(o.output_dir) / "cycle-3.mesh");
    std::stringstream ss;
    ss << in.rdbuf();
    mesh[run] = ss.str();
  }
  EXPECT_EQ(csv[0], csv[1]);
  EXPECT_FALSE(mesh[0].empty());
  EXPECT_EQ(mesh[0], mesh[1]);
}

// Mitchell's Kellogg problem (examples/problems/kellogg.prm): a piecewise
// coefficient (x·y > 0 ? R : 1) on a .poly domain whose axes are interface
// segments. Every adapted mesh keeps the interfaces (marker 5, on the axes,
// total length 4), the refinement goes to the singular point, and the
// errors fall. (Its optimal rates need element sizes near N^-5 at the
// origin, many more cycles than a test affords.)
TEST(Loop, KelloggKeepsItsInterfacesAndRefinesAtTheSingularity) {
  const ProblemFile f = suite_problem("kellogg", {"Adaptation/cycles=5"});
  StudyOptions o;
  o.output_dir = test::temp_dir().string();
  const StudyReport r = run_adaptive_study(f, o);
  ASSERT_EQ(r.cycles.size(), 5u);
  double r_min_initial = 0;
  for (std::size_t k = 0; k < r.cycles.size(); ++k) {
    const Mesh m = read_mesh(
        (std::filesystem::path(o.output_dir) / ("cycle-" + std::to_string(k) + ".mesh")).string());
    double length = 0;
    for (std::size_t e = 0; e < m.edges.size(); ++e) {
      if (m.edge_markers[e] != 5) continue;
      const Point2& a = m.points[m.edges[e][0]];
      const Point2& b = m.points[m.edges[e][1]];
      EXPECT_TRUE((a[0] == 0 && b[0] == 0) || (a[1] == 0 && b[1] == 0))
          << "cycle " << k << " edge " << e;
      length += std::hypot(b[0] - a[0], b[1] - a[1]);
    }
    EXPECT_NEAR(length, 4.0, 1e-12) << "cycle " << k;
    EXPECT_EQ(MeshTopology(m).n_sides(), 4) << "cycle " << k;
    if (k > 0) {
      EXPECT_LT(*r.cycles[k].error_energy, *r.cycles[k - 1].error_energy) << "cycle " << k;
      EXPECT_LT(*r.cycles[k].error_L2, *r.cycles[k - 1].error_L2) << "cycle " << k;
    }
    double r_min = INFINITY;
    for (const auto& p : m.points)
      if (p[0] != 0 || p[1] != 0) r_min = std::min(r_min, std::hypot(p[0], p[1]));
    if (k == 0) r_min_initial = r_min;
    if (k + 1 == r.cycles.size()) {
      EXPECT_LT(r_min, r_min_initial / 50);  // measured: 0.2 -> 0.0013
    }
  }
  EXPECT_LE(study_rate(r, "error_energy", 1), -0.2);
  EXPECT_LE(study_rate(r, "error_L2", 1), -0.4);
}

// Estimator grading: where the residual indicator is far above the mean
// the recovered Hessian under-resolves the singularity; raising the metric
// there, cycle after cycle, grades the mesh deeper into kellogg's r^0.1
// and lshape's r^(2/3) corner. Against the Hessian metric alone (error-only
// loop, so that only the metric differs), the errors fall at no more
// vertices, and a smooth solution (poisson) never triggers it.
TEST(Loop, EstimatorGradingResolvesSingularitiesTheHessianMisses) {
  StudyOptions o;
  o.write_cycle_files = false;
  const auto last = [&](const std::string& name, bool grading) {
    const ProblemFile f = suite_problem(
        name, {"Adaptation/cycles=6", "Co-adaptation/enabled=false",
               std::string("Adaptation/estimator grading=") + (grading ? "true" : "false")});
    return run_adaptive_study(f, o).cycles.back();
  };
  const auto kg = last("kellogg", true), kh = last("kellogg", false);
  EXPECT_LE(kg.n_vertices, kh.n_vertices);  // no more vertices for the smaller errors
  EXPECT_LT(*kg.error_energy, 0.8 * *kh.error_energy);
  EXPECT_LT(*kg.error_L2, 0.6 * *kh.error_L2);
  const auto lg = last("lshape", true), lh = last("lshape", false);
  EXPECT_LT(*lg.error_H1, 0.95 * *lh.error_H1);
  const auto pg = last("poisson", true), ph = last("poisson", false);
  EXPECT_DOUBLE_EQ(*pg.error_H1, *ph.error_H1);
}

// Balanced stopping: the co-adapted loop's AMG-PCG solves end at an
// algebraic error of Co-adaptation/stopping share × the predicted
// discretization error, not at Solver/tolerance.
TEST(Loop, BalancedStoppingSavesIterationsAndKeepsTheError) {
  StudyOptions o;
  o.write_cycle_files = false;
  // The Hessian metric alone: the estimator grading reads indicators that
  // carry each run's algebraic error and changes the two runs' meshes
  // differently, so the sums would compare meshes, not stops.
  const std::vector<std::string> sets{"Adaptation/cycles=5", "Adaptation/initial complexity=300",
                                      "Adaptation/estimator grading=false"};
  for (const std::string name : {"poisson", "smooth-aniso"}) {
    auto full_sets = sets;
    full_sets.push_back("Co-adaptation/stopping share=0");
    const StudyReport balanced = run_adaptive_study(suite_problem(name, sets), o);
    const StudyReport full = run_adaptive_study(suite_problem(name, full_sets), o);
    ASSERT_EQ(balanced.cycles.size(), full.cycles.size());
    // Cycle 1 is the same mesh and matrix in both (cycle 0 has no
    // prediction and solves to the tolerance): the balanced stop's own
    // effect on the error, and the policy's extrapolated count.
    const auto& b1 = balanced.cycles[1];
    const auto& f1 = full.cycles[1];
    ASSERT_EQ(b1.n_vertices, f1.n_vertices) << name;
    EXPECT_TRUE(b1.solver.stopped_on_energy) << name;
    EXPECT_LT(b1.solver.iterations, f1.solver.iterations) << name;
    EXPECT_GT(b1.solver.relative_residual, 1e3 * f1.solver.relative_residual) << name;
    EXPECT_NEAR(*b1.error_L2, *f1.error_L2, 1e-3 * *f1.error_L2) << name;
    EXPECT_NEAR(*b1.error_H1, *f1.error_H1, 1e-3 * *f1.error_H1) << name;
    EXPECT_NEAR(b1.diagnostics.iterations_to_tolerance.value(), f1.solver.iterations, 2) << name;
    int its_balanced = 0, its_full = 0;
    for (std::size_t k = 1; k < balanced.cycles.size(); ++k) {
      const auto& c = balanced.cycles[k];
      its_balanced += c.solver.iterations;
      its_full += full.cycles[k].solver.iterations;
      // The check after the fact holds on every cycle: the algebraic error's
      // bound is at most twice the share of this cycle's estimate.
      ASSERT_TRUE(c.diagnostics.stopping_share.has_value()) << name << " cycle " << k;
      EXPECT_LE(c.diagnostics.stopping_share.value(), 2 * 0.001) << name << " cycle " << k;
      EXPECT_GT(c.diagnostics.stopping_energy_tolerance.value(), 0) << name << " cycle " << k;
    }
    EXPECT_LE(its_balanced, 0.75 * its_full) << name;
    // The same errors as long as the meshes are built for the same shape
    // targets (the balanced run judges the iterations it extrapolates, the
    // full run those it did: the policy's decisions may part later, and
    // with them the meshes); the solutions' algebraic errors still move
    // the recovered Hessians, and the meshes, a little.
    int same = 0;
    for (std::size_t k = 1; k < balanced.cycles.size(); ++k) {
      const auto& b = balanced.cycles[k];
      const auto& f = full.cycles[k];
      // (Each cycle records the targets it decided for the next.)
      const PolicyNumbers &pb = *balanced.cycles[k - 1].policy, &pf = *full.cycles[k - 1].policy;
      const bool targets =
          pb.a_max == pf.a_max && pb.alignment == pf.alignment && pb.k_delaunay == pf.k_delaunay;
      if (!targets) break;
      ++same;
      EXPECT_NEAR(*b.error_L2, *f.error_L2, 0.05 * *f.error_L2) << name << " cycle " << k;
      EXPECT_NEAR(*b.error_H1, *f.error_H1, 0.05 * *f.error_H1) << name << " cycle " << k;
    }
    EXPECT_GE(same, 3) << name;
  }
}

// The exit status of a study: 2 with a message naming the cycle when a solve
// did not converge or the remesher could not reach the metric, else 0.
TEST(Loop, StudyFailureNamesTheCycleAndTheCause) {
  StudyReport r;
  r.cycles.resize(3);
  for (int k = 0; k < 3; ++k) r.cycles[k].cycle = k;
  EXPECT_EQ(study_failure(r).status, 0);
  r.cycles[2].remesh_message = "54154 vertices after 4 passes";
  StudyFailure f = study_failure(r);
  EXPECT_EQ(f.status, 2);
  EXPECT_EQ(f.message,
            "the remesher did not reach the metric in cycle 2: 54154 vertices after 4 passes");
  r.cycles[1].solver.status = SolveStatus::NotConverged;
  r.cycles[1].solver.iterations = 2000;
  f = study_failure(r);
  EXPECT_EQ(f.status, 2);
  EXPECT_NE(f.message.find("did not converge in cycle 1"), std::string::npos) << f.message;
  // The record reaches report.json.
  const auto j = nlohmann::json::parse(to_json(r, "test"));
  EXPECT_EQ(j["cycles"][2]["remesher"]["status"], "degraded");
  EXPECT_FALSE(j["cycles"][0].contains("remesher"));
}

// Mitchell's collection (examples/problems): re-entrant corners of two more
// angles, the boundary and the interior line singularity, and multiple
// difficulties in one solution. Per problem, after 6 cycles: the H¹ rate
// from cycle 1, the last cycle's effectivity, and the accuracy the
// co-adapted loop keeps against the error-only loop (fair baseline) at the
// same vertex count — deterministic, unlike the times, which the suite
// (scripts/suite) compares at equal error.
struct CollectionCase {
  const char* name;
  double h1_rate_at_most;  ///< optimal: −0.5
  double effectivity_lo, effectivity_hi;
  double h1_ratio_at_most;  ///< co-adapted / error-only H¹ error, last cycle
};

TEST(Loop, MitchellCollectionRatesEffectivityAndKeptAccuracy) {
  const CollectionCase cases[] = {
      {"corner-5pi4", -0.55, 0.8, 1.25, 1.02},
      {"corner-7pi4", -0.5, 0.8, 1.25, 1.02},
      // A cap the model priced as free (predicted error x1.00) costs 7 % in
      // H¹ here: the model's shortfall, kept in sight by this bound.
      {"interior-line", -0.5, 0.8, 1.25, 1.08},
      // Pre-asymptotic (four features resolved one after the other).
      {"multiple-difficulties", -0.9, 0.8, 1.25, 1.12},
      // Short of the target: x^0.6 needs elements near N^-5 wide at x = 0;
      // the estimator grading reaches H1 ≈ N^-0.3, the ZZ estimate is half
      // the error.
      {"boundary-line", -0.3, 0.45, 0.65, 1.05},
  };
  StudyOptions o;
  o.write_cycle_files = false;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const StudyReport co = run_adaptive_study(suite_problem(c.name, {"Adaptation/cycles=6"}), o);
    const StudyReport err = run_adaptive_study(
        suite_problem(c.name, {"Adaptation/cycles=6", "Co-adaptation/enabled=false"}), o);
    EXPECT_LE(study_rate(co, "error_H1", 1), c.h1_rate_at_most);
    EXPECT_GE(*co.cycles.back().effectivity, c.effectivity_lo);
    EXPECT_LE(*co.cycles.back().effectivity, c.effectivity_hi);
    ASSERT_EQ(co.cycles.back().n_vertices, err.cycles.back().n_vertices);
    EXPECT_LE(*co.cycles.back().error_H1, c.h1_ratio_at_most * *err.cycles.back().error_H1);
  }
}
