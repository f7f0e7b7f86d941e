// The coadapt command line as a user meets it: outputs of `solve`, `mesh`
// and `demo`, exit statuses, and one-line messages naming each fault.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/metric.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace coadapt;

namespace {

struct Outcome {
  int status;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs `coadapt ARGS` in `dir` (the child gets no MPI environment of ours).
Outcome run_coadapt(const fs::path& dir, const std::string& args) {
  const std::string cmd = "cd '" + dir.string() + "' && env -u OMPI_COMM_WORLD_SIZE -u PMIX_RANK '" +
                          std::string(COADAPT_BINARY) + "' " + args + " > stdout.txt 2> stderr.txt";
  const int raw = std::system(cmd.c_str());
  Outcome r{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(dir / "stdout.txt"), slurp(dir / "stderr.txt")};
  fs::remove(dir / "stdout.txt");
  fs::remove(dir / "stderr.txt");
  return r;
}

std::string problem(const char* name) { return test::problems_dir() + "/" + name + ".prm"; }

int count_lines(const std::string& s) {
  int n = 0;
  for (const char c : s) n += c == '\n';
  return n;
}

}  // namespace

TEST(Driver, SolveWritesEverythingInterfaceMdLists) {
  const auto dir = test::temp_dir();
  const Outcome r = run_coadapt(dir, "solve " + problem("poisson") + " --set Adaptation/cycles=3 --output res --json copy.json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("| cycle | vertices |"), std::string::npos);
  for (const char* f : {"table.md", "table.csv", "report.json", "convergence.svg", "cycle-0.mesh", "cycle-0.sol",
                        "cycle-0.vtu", "cycle-2.mesh", "cycle-2.sol", "cycle-2.vtu", "mesh-2.svg"})
    EXPECT_TRUE(fs::exists(dir / "res" / f)) << f;
  EXPECT_TRUE(fs::exists(dir / "copy.json"));
  const auto j = nlohmann::json::parse(slurp(dir / "res" / "report.json"));
  EXPECT_EQ(j["command"], "solve");
  ASSERT_EQ(j["cycles"].size(), 3u);
  const auto& c = j["cycles"][2];
  for (const char* k : {"cycle", "n_vertices", "n_cells", "n_dofs", "error_L2", "error_H1", "estimate",
                        "effectivity", "solver", "mesh_quality", "times", "coadaptation"})
    EXPECT_TRUE(c.contains(k)) << k;
  EXPECT_EQ(c["solver"]["type"], "amg-pcg");
  EXPECT_TRUE(c["solver"]["converged"].get<bool>());
  EXPECT_LE(c["solver"]["iterations"].get<int>(), 15);
  EXPECT_TRUE(c["estimate"].is_null());
  EXPECT_NEAR(j["rates"]["error_L2"].get<double>(), -1.0, 0.08);
  EXPECT_NEAR(j["rates"]["error_H1"].get<double>(), -0.5, 0.05);
  EXPECT_EQ(j["parameters"]["Adaptation/cycles"], "3");
  // The mesh and the solution files belong together.
  const Mesh m = read_medit_mesh((dir / "res" / "cycle-2.mesh").string());
  const VertexField u = read_medit_sol((dir / "res" / "cycle-2.sol").string());
  EXPECT_EQ(u.n_vertices(), m.n_vertices());
  EXPECT_EQ(c["n_vertices"].get<int>(), m.n_vertices());
  EXPECT_EQ(slurp(dir / "res" / "cycle-0.vtu").rfind("<?xml", 0), 0u);
  EXPECT_EQ(count_lines(slurp(dir / "res" / "table.csv")), 4);
}

TEST(Driver, MeshCommandAndDemo) {
  const auto dir = test::temp_dir();
  const Outcome r = run_coadapt(dir, "mesh " + problem("lshape") + " --out l.mesh");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("wrote l.mesh"), std::string::npos);
  EXPECT_NEAR(read_medit_mesh((dir / "l.mesh").string()).area(), 3.0, 1e-12);

  const Outcome d = run_coadapt(dir, "demo --set Adaptation/cycles=2 --output demo --quiet");
  ASSERT_EQ(d.status, 0) << d.err;
  EXPECT_TRUE(fs::exists(dir / "demo" / "report.json"));
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "demo" / "report.json"))["command"], "demo");

  const Outcome h = run_coadapt(dir, "--help");
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.out.find("solve"), std::string::npos);
  const Outcome p = run_coadapt(dir, "--print-parameters");
  EXPECT_EQ(p.status, 0);
  EXPECT_NE(p.out.find("subsection Co-adaptation"), std::string::npos);
}

TEST(Driver, BadInputExitsOneWithOneLine) {
  const auto dir = test::temp_dir();
  test::write_text(dir / "key.prm", "subsection Problem\n  set domian = lshape\nend\n");
  test::write_text(dir / "expr.prm", "subsection Problem\n  set rhs = sin(pi*x\nend\n");
  test::write_text(dir / "dom.prm", "subsection Problem\n  set domain = circle(1)\nend\n");
  test::write_text(dir / "deg.prm", "subsection Discretization\n  set degree = 3\nend\n");
  test::write_text(dir / "ok.prm", "subsection Adaptation\n  set cycles = 1\nend\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"solve missing.prm", "missing.prm: no such file"},
      {"solve key.prm", "key.prm:2: No entry with name <domian>"},
      {"solve expr.prm", "expr.prm: Problem/rhs: cannot parse 'sin(pi*x'"},
      {"solve dom.prm", "dom.prm: Problem/domain: unknown domain 'circle(1)'"},
      {"solve deg.prm", "deg.prm:2: The entry value 3 for the entry named degree"},
      {"solve ok.prm --set Discretization/degree=3", "--set 'Discretization/degree=3'"},
      {"solve ok.prm --set Nope/x=1", "unknown parameter 'Nope/x'"},
      {"mesh dom.prm --out m.mesh", "unknown domain 'circle(1)'"},
      {"frobnicate", "frobnicate"},
      {"solve", "problem is required"},
  };
  for (const auto& [args, needle] : cases) {
    SCOPED_TRACE(args);
    const bool study = args.rfind("solve", 0) == 0;
    const Outcome r = run_coadapt(dir, study ? args + " --output never" : args);
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "never")) << "output written for bad input";
    EXPECT_FALSE(fs::exists(dir / "m.mesh"));
  }
}

TEST(Driver, SolverFailureExitsTwoAndKeepsResults) {
  const auto dir = test::temp_dir();
  const Outcome r = run_coadapt(dir, "solve " + problem("poisson") +
                                 " --set Adaptation/cycles=2 --set 'Solver/max iterations=2' --output res --quiet");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("did not converge"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(slurp(dir / "res" / "report.json"));
  EXPECT_FALSE(j["cycles"][0]["solver"]["converged"].get<bool>());
  EXPECT_EQ(j["cycles"][0]["solver"]["status"], "not converged");
}

TEST(Driver, SameInputSameOutput) {
  const auto dir = test::temp_dir();
  const std::string args = " --set Adaptation/cycles=2 --set Output/vtu=false --quiet --output ";
  ASSERT_EQ(run_coadapt(dir, "solve " + problem("lshape") + args + "a").status, 0);
  ASSERT_EQ(run_coadapt(dir, "solve " + problem("lshape") + args + "b").status, 0);
  for (const char* f : {"cycle-0.mesh", "cycle-1.mesh", "cycle-1.sol", "mesh-1.svg"})
    EXPECT_EQ(slurp(dir / "a" / f), slurp(dir / "b" / f)) << f;
}

TEST(Driver, RemeshAndQuality) {
  const auto dir = test::temp_dir();
  ASSERT_EQ(run_coadapt(dir, "mesh " + problem("poisson") + " --out in.mesh").status, 0);
  const std::string size = " --size-expr '0.05; 0.004+2*(0.05-0.004)*abs(y-0.5); 0'";
  const Outcome r = run_coadapt(dir, "remesh --mesh in.mesh" + size + " --out r/out.mesh --json r.json --quiet");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f : {"r/out.mesh", "r/out.vtu", "r/out.svg", "r.json"}) EXPECT_TRUE(fs::exists(dir / f)) << f;
  const auto j = nlohmann::json::parse(slurp(dir / "r.json"));
  for (const char* k : {"n_vertices", "n_triangles", "complexity", "unit_edge_fraction", "edge_length_min",
                        "edge_length_mean", "edge_length_max", "quality_min", "quality_mean", "inverted", "time_s"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["inverted"], 0);
  EXPECT_GE(j["unit_edge_fraction"].get<double>(), 0.97);
  const Mesh m = read_medit_mesh((dir / "r/out.mesh").string());
  EXPECT_EQ(m.n_vertices(), j["n_vertices"].get<int>());
  // quality of the written mesh against the same metric agrees with the report.
  const Outcome q = run_coadapt(dir, "quality --mesh r/out.mesh" + size);
  ASSERT_EQ(q.status, 0) << q.err;
  const auto jq = nlohmann::json::parse(q.out);
  EXPECT_NEAR(jq["quality_mean"].get<double>(), j["quality_mean"].get<double>(), 1e-9);
  // A target vertex count.
  const Outcome t = run_coadapt(dir, "remesh --mesh in.mesh" + size + " --vertices 3000 --out t.mesh --json t.json --quiet");
  ASSERT_EQ(t.status, 0) << t.err;
  const int n = nlohmann::json::parse(slurp(dir / "t.json"))["n_vertices"];
  EXPECT_GE(n, 2850);
  EXPECT_LE(n, 3150);
  // A tensor .sol metric on the input mesh: written by coadapt, read back.
  const Mesh in = read_medit_mesh((dir / "in.mesh").string());
  VertexField f{3, {}};
  for (const auto& p : in.points) {
    const Tensor2 t = from_sizes(0.02, 0.005 + 0.05 * p[0], 0.4);
    f.values.insert(f.values.end(), {t.m11, t.m12, t.m22});
  }
  write_medit_sol(f, (dir / "m.sol").string());
  EXPECT_EQ(run_coadapt(dir, "remesh --mesh in.mesh --metric m.sol --out s.mesh --quiet").status, 0);
}

TEST(Driver, BadMetricsAreNamed) {
  const auto dir = test::temp_dir();
  ASSERT_EQ(run_coadapt(dir, "mesh " + problem("poisson") + " --out in.mesh").status, 0);
  const Mesh in = read_medit_mesh((dir / "in.mesh").string());
  VertexField bad{3, {}};
  for (int v = 0; v < in.n_vertices(); ++v) bad.values.insert(bad.values.end(), {1.0, v == 7 ? 5.0 : 0.0, 1.0});
  write_medit_sol(bad, (dir / "bad.sol").string());
  write_medit_sol({1, {0.1, 0.2}}, (dir / "short.sol").string());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--metric bad.sol", "bad.sol: vertex 8: tensor (1, 5, 1) is not symmetric positive definite"},
      {"--metric short.sol", "short.sol: 2 values for a mesh of"},
      {"--metric-expr '1; 2; 1'", "--metric-expr: tensor (1, 2, 1) at ("},
      {"--metric-expr '1; 0'", "--metric-expr: expected 3 expressions"},
      {"--size-expr '0.1; x-0.5; 0'", "--size-expr: sizes"},
      {"--size-expr '0.1; sqrt(x-2); 0'", "--size-expr: 'sqrt(x-2)' evaluates to"},
      {"--metric-expr '1; 0; 1' --size-expr '1; 1; 0'", "give exactly one of"},
  };
  for (const auto& [args, needle] : cases) {
    SCOPED_TRACE(args);
    const Outcome r = run_coadapt(dir, "remesh --mesh in.mesh " + args + " --out never.mesh --quiet");
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "never.mesh"));
  }
}
