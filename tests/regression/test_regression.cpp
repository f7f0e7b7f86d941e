// Regression of convergence tables: every suite problem runs at reduced size
// and its table is compared with the expected one stored in
// tests/regression/expected/NAME.json, column by column with tolerances:
// rates ±0.05, errors and estimates ±10 %, AMG iterations ±20 % (at least
// ±1), vertex counts ±10 % (a range). After a deliberate change:
//
//     build/bin/test_regression --update-expected
//
// rewrites the expected files (then review the diff and commit it).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "coadapt/adapt/adaptive_loop.hpp"
#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/solver/mpi.hpp"
#include "coadapt/solver/parameters.hpp"

using namespace coadapt;
using nlohmann::json;

namespace {

bool update_expected = false;

const std::vector<std::string> reduced = {"Adaptation/cycles=5",
                                          "Adaptation/initial complexity=250",
                                          "Adaptation/complexity growth=2",
                                          "Co-adaptation/compare=false",
                                          "Output/vtu=false",
                                          "Output/plots=false",
                                          "Co-adaptation/cg diagnostic iterations=0"};

json run(const std::string& name) {
  const ProblemFile f =
      read_problem_file(std::string(COADAPT_PROBLEMS_DIR) + "/" + name + ".prm", reduced);
  StudyOptions o;
  o.write_cycle_files = false;
  const StudyReport r = run_adaptive_study(f, o);
  json doc;
  doc["problem"] = name;
  doc["settings"] = reduced;
  for (const auto& c : r.cycles) {
    json row;
    row["cycle"] = c.cycle;
    row["n_vertices"] = c.n_vertices;
    row["iterations"] = c.solver.iterations;
    row["estimate"] = c.estimate ? json(*c.estimate) : json(nullptr);
    row["error_L2"] = c.error_L2 ? json(*c.error_L2) : json(nullptr);
    row["error_H1"] = c.error_H1 ? json(*c.error_H1) : json(nullptr);
    // As report.json has it: the count the policy judged, else the loop's.
    const auto& bv = c.policy && c.policy->bound_violations ? c.policy->bound_violations
                                                            : c.diagnostics.bound_violations;
    row["bound_violations"] = bv ? json(*bv) : json(nullptr);
    doc["cycles"].push_back(row);
  }
  const double l2 = study_rate(r, "error_L2", 1), h1 = study_rate(r, "error_H1", 1);
  doc["rates_from_cycle_1"] = {{"error_L2", std::isfinite(l2) ? json(l2) : json(nullptr)},
                               {"error_H1", std::isfinite(h1) ? json(h1) : json(nullptr)}};
  return doc;
}

void expect_relative(const json& got, const json& want, double tol, const std::string& what) {
  if (want.is_null()) {
    EXPECT_TRUE(got.is_null()) << what;
    return;
  }
  ASSERT_FALSE(got.is_null()) << what;
  const double g = got.get<double>(), w = want.get<double>();
  EXPECT_LE(std::abs(g - w), tol * std::abs(w))
      << what << ": got " << g << ", expected " << w << " ±" << 100 * tol << " %";
}

class Regression : public ::testing::TestWithParam<std::string> {};

TEST_P(Regression, TableMatchesTheExpectedOne) {
  const std::string name = GetParam();
  const std::filesystem::path path = std::filesystem::path(COADAPT_EXPECTED_DIR) / (name + ".json");
  const json got = run(name);
  if (update_expected) {
    write_file_atomically(path.string(), [&](std::ostream& o) { o << got.dump(2) << "\n"; });
    std::printf("updated %s\n", path.string().c_str());
    return;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in) << path << " is missing: run test_regression --update-expected";
  const json want = json::parse(in);
  ASSERT_EQ(want["settings"], got["settings"]) << "the expected table was made with other settings";
  ASSERT_EQ(want["cycles"].size(), got["cycles"].size());
  for (std::size_t k = 0; k < want["cycles"].size(); ++k) {
    const auto& w = want["cycles"][k];
    const auto& g = got["cycles"][k];
    const std::string at = name + " cycle " + std::to_string(k);
    expect_relative(g["n_vertices"], w["n_vertices"], 0.10, at + " n_vertices");
    const int wi = w["iterations"].get<int>(), gi = g["iterations"].get<int>();
    EXPECT_LE(std::abs(gi - wi), std::max(1.0, 0.2 * wi))
        << at << " iterations: got " << gi << ", expected " << wi << " ±20 %";
    expect_relative(g["estimate"], w["estimate"], 0.10, at + " estimate");
    expect_relative(g["error_L2"], w["error_L2"], 0.10, at + " error_L2");
    expect_relative(g["error_H1"], w["error_H1"], 0.10, at + " error_H1");
    if (!w["bound_violations"].is_null()) {
      EXPECT_EQ(g["bound_violations"], w["bound_violations"]) << at;
    }
  }
  for (const char* col : {"error_L2", "error_H1"}) {
    const auto& w = want["rates_from_cycle_1"][col];
    const auto& g = got["rates_from_cycle_1"][col];
    if (w.is_null()) continue;
    EXPECT_NEAR(g.get<double>(), w.get<double>(), 0.05) << name << " rate " << col;
  }
}

INSTANTIATE_TEST_SUITE_P(Suite, Regression,
                         ::testing::Values("smooth-aniso", "boundary-layer", "lshape", "peak",
                                           "wavefront-mild", "internal-layer", "dmp-aniso",
                                           "poisson", "variable-aniso"),
                         [](const auto& info) {
                           std::string s = info.param;
                           for (char& c : s)
                             if (c == '-') c = '_';
                           return s;
                         });

}  // namespace

int main(int argc, char** argv) {
  MpiSession mpi(argc, argv);
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::string(argv[i]) == "--update-expected")
      update_expected = true;
    else
      args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  args.push_back(nullptr);  // argv[argc] is a null pointer (gtest reads it; ASan found it missing)
  ::testing::InitGoogleTest(&n, args.data());
  return RUN_ALL_TESTS();
}
