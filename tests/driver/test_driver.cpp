// The coadapt command line as a user meets it: outputs of `solve`, `mesh`
// and `demo`, exit statuses, and one-line messages naming each fault.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/metric.hpp"
#include "coadapt/mesh/volume_domain.hpp"
#include "driver_util.hpp"
#include "test_util.hpp"

using namespace coadapt;
using namespace coadapt::test;

TEST(Driver, SolveWritesEveryOutputTheCliDocLists) {
  const auto dir = test::temp_dir();
  const Outcome r =
      run_coadapt(dir, "solve " + problem("poisson") +
                           " --set Adaptation/cycles=3 --output res --json copy.json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("| cycle | vertices |"), std::string::npos);
  for (const char* f : {"table.md", "table.csv", "report.json", "convergence.svg",
                        "convergence.png", "cycle-0.mesh", "cycle-0.sol", "cycle-0.vtu",
                        "cycle-2.mesh", "cycle-2.sol", "cycle-2.vtu", "mesh-2.svg"})
    EXPECT_TRUE(fs::exists(dir / "res" / f)) << f;
  EXPECT_TRUE(fs::exists(dir / "copy.json"));
  const auto j = nlohmann::json::parse(slurp(dir / "res" / "report.json"));
  EXPECT_EQ(j["command"], "solve");
  ASSERT_EQ(j["cycles"].size(), 3u);
  const auto& c = j["cycles"][2];
  for (const char* k :
       {"cycle", "n_vertices", "n_cells", "n_dofs", "error_L2", "error_H1", "error_energy",
        "estimate", "effectivity", "solver", "mesh_quality", "times", "coadaptation"})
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
  const Outcome r = run_coadapt(
      dir, "solve " + problem("poisson") +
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
  const Outcome r =
      run_coadapt(dir, "remesh --mesh in.mesh" + size + " --out r/out.mesh --json r.json --quiet");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f : {"r/out.mesh", "r.json"}) EXPECT_TRUE(fs::exists(dir / f)) << f;
  const auto j = nlohmann::json::parse(slurp(dir / "r.json"));
  for (const char* k :
       {"n_vertices", "n_triangles", "complexity", "unit_edge_fraction", "edge_length_min",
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
  const Outcome t = run_coadapt(
      dir, "remesh --mesh in.mesh" + size + " --vertices 3000 --out t.mesh --json t.json --quiet");
  ASSERT_EQ(t.status, 0) << t.err;
  const auto jt = nlohmann::json::parse(slurp(dir / "t.json"));
  EXPECT_EQ(jt["n_vertices"].get<int>(), 3000) << "exactly the count asked";
  EXPECT_EQ(read_medit_mesh((dir / "t.mesh").string()).n_vertices(), 3000);
  EXPECT_NE(jt["count_adjustment"].get<int>(), 0);
  EXPECT_GE(jt["unit_edge_fraction"].get<double>(), 0.99);
  EXPECT_EQ(jt["status"], "converged");
  // A tensor .sol metric on the input mesh: written by coadapt, read back.
  const Mesh in = read_medit_mesh((dir / "in.mesh").string());
  VertexField f{3, {}};
  for (const auto& p : in.points) {
    const Tensor2 t = from_sizes(0.02, 0.005 + 0.05 * p[0], 0.4);
    f.values.insert(f.values.end(), {t.m11, t.m12, t.m22});
  }
  write_medit_sol(f, (dir / "m.sol").string());
  EXPECT_EQ(run_coadapt(dir, "remesh --mesh in.mesh --metric m.sol --out s.mesh --quiet").status,
            0);
}

TEST(Driver, RemeshWritesOnlyTheMeshAndTheJsonAskedFor) {
  const auto dir = test::temp_dir();
  ASSERT_EQ(run_coadapt(dir, "mesh " + problem("poisson") + " --out in.mesh").status, 0);
  const std::string size = " --size-expr '0.05; 0.01; 0'";
  const auto listing = [](const fs::path& d) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(d)) names.insert(e.path().filename().string());
    return names;
  };
  fs::create_directories(dir / "a");
  ASSERT_EQ(run_coadapt(dir, "remesh --mesh in.mesh" + size + " --out a/out.mesh --quiet").status,
            0);
  EXPECT_EQ(listing(dir / "a"), (std::set<std::string>{"out.mesh"}));
  fs::create_directories(dir / "b");
  ASSERT_EQ(
      run_coadapt(dir, "remesh --mesh in.mesh" + size + " --out b/out.mesh --json b/r.json --quiet")
          .status,
      0);
  EXPECT_EQ(listing(dir / "b"), (std::set<std::string>{"out.mesh", "r.json"}));
  fs::create_directories(dir / "c");
  const Outcome c = run_coadapt(dir, "remesh --mesh in.mesh" + size +
                                         " --out c/out.mesh --json c/r.json --vtu --svg --quiet");
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_EQ(listing(dir / "c"),
            (std::set<std::string>{"out.mesh", "out.svg", "out.vtu", "r.json"}));
  const auto j = nlohmann::json::parse(slurp(dir / "c" / "r.json"));
  EXPECT_EQ(j["outputs"].size(), 3u);
  EXPECT_EQ(slurp(dir / "c" / "out.vtu").rfind("<?xml", 0), 0u);
  EXPECT_NE(slurp(dir / "c" / "out.svg").find("<polygon"), std::string::npos);
}

TEST(Driver, BadMetricsAreNamed) {
  const auto dir = test::temp_dir();
  ASSERT_EQ(run_coadapt(dir, "mesh " + problem("poisson") + " --out in.mesh").status, 0);
  const Mesh in = read_medit_mesh((dir / "in.mesh").string());
  VertexField bad{3, {}};
  for (int v = 0; v < in.n_vertices(); ++v)
    bad.values.insert(bad.values.end(), {1.0, v == 7 ? 5.0 : 0.0, 1.0});
  write_medit_sol(bad, (dir / "bad.sol").string());
  write_medit_sol({1, {0.1, 0.2}}, (dir / "short.sol").string());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--metric bad.sol",
       "bad.sol: vertex 8: tensor (1, 5, 1) is not symmetric positive definite"},
      {"--metric short.sol", "short.sol: 2 values for a mesh of"},
      {"--metric-expr '1; 2; 1'", "--metric-expr: tensor (1, 2, 1) at ("},
      {"--metric-expr '1; 0'", "--metric-expr: expected 3 expressions"},
      {"--size-expr '0.1; x-0.5; 0'", "--size-expr: sizes"},
      {"--size-expr '0.1; sqrt(x-2); 0'", "--size-expr: 'sqrt(x-2)' evaluates to"},
      {"--metric-expr '1; 0; 1' --size-expr '1; 1; 0'", "--metric-expr excludes --size-expr"},
      {"", "give exactly one of"},
  };
  for (const auto& [args, needle] : cases) {
    SCOPED_TRACE(args);
    const Outcome r =
        run_coadapt(dir, "remesh --mesh in.mesh " + args + " --out never.mesh --quiet");
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "never.mesh"));
  }
}

namespace {

/// Runs `coadapt ARGS` expecting exit status 1, a one-line message containing
/// `needle`, and no output file `never`.
void expect_bad_input(const fs::path& dir, const std::string& args, const std::string& needle,
                      const char* never = "never") {
  SCOPED_TRACE(args);
  const Outcome r = run_coadapt(dir, args);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / never)) << "output written for bad input";
}

std::string poly(const std::vector<Point2>& v, const std::vector<std::array<int, 2>>& s,
                 const std::vector<Point2>& holes = {}) {
  std::ostringstream o;
  o << v.size() << " 2 0 1\n";
  for (std::size_t i = 0; i < v.size(); ++i)
    o << i + 1 << ' ' << v[i][0] << ' ' << v[i][1] << " 1\n";
  o << s.size() << " 1\n";
  for (std::size_t i = 0; i < s.size(); ++i)
    o << i + 1 << ' ' << s[i][0] << ' ' << s[i][1] << " 1\n";
  o << holes.size() << "\n";
  for (std::size_t i = 0; i < holes.size(); ++i)
    o << i + 1 << ' ' << holes[i][0] << ' ' << holes[i][1] << "\n";
  return o.str();
}

std::string medit2d(const std::vector<Point2>& v, const std::vector<std::array<int, 3>>& t) {
  std::ostringstream o;
  o << "MeshVersionFormatted 2\nDimension 2\nVertices\n" << v.size() << "\n";
  for (const auto& p : v) o << p[0] << ' ' << p[1] << " 0\n";
  o << "Triangles\n" << t.size() << "\n";
  for (const auto& x : t) o << x[0] << ' ' << x[1] << ' ' << x[2] << " 0\n";
  o << "End\n";
  return o.str();
}

}  // namespace

TEST(Driver, PlanarGraphFaultsAreNamed) {
  const auto dir = test::temp_dir();
  const std::vector<Point2> sq = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const std::vector<std::array<int, 2>> ring = {{1, 2}, {2, 3}, {3, 4}, {4, 1}};
  auto with = [](std::vector<Point2> v, const std::vector<Point2>& more) {
    v.insert(v.end(), more.begin(), more.end());
    return v;
  };
  auto plus = [](std::vector<std::array<int, 2>> s, const std::vector<std::array<int, 2>>& more) {
    s.insert(s.end(), more.begin(), more.end());
    return s;
  };
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"cross", poly({{0, 0}, {1, 1}, {1, 0}, {0, 1}}, ring),
       "segments 1 and 3 cross ((0, 0)-(1, 1) and (1, 0)-(0, 1))"},
      {"overlap", poly(with(sq, {{0.5, 0}}), plus(ring, {{1, 5}, {5, 2}})),
       "segments 1 and 5 overlap"},
      {"duplicate", poly(with(sq, {{1, 1}}), plus(ring, {{3, 5}})),
       "vertices 3 and 5 coincide at (1, 1)"},
      {"dangling", poly(with(sq, {{0.5, 0.5}}), plus(ring, {{1, 5}})),
       "segment 5 ends at vertex 5 (0.5, 0.5) where no other segment continues it (dangling "
       "segment"},
      {"unclosed", poly(sq, {{1, 2}, {2, 3}, {3, 4}}), "the boundary is not closed"},
      {"hole", poly(sq, ring, {{2, 2}}), "': hole 1 seed (2, 2) lies outside the domain"},
      // A vertex on no segment, on the interior of segment 2 (the file numbers from 1).
      {"onsegment", poly(with(sq, {{1, 0.25}}), ring),
       "vertex 5 (1, 0.25) lies on segment 2 ((1, 0)-(1, 1)) but is not one of its ends"},
  };
  for (const auto& [name, text, needle] : cases) {
    test::write_text(dir / (name + ".poly"), text);
    test::write_text(dir / (name + ".prm"),
                     "subsection Problem\n  set domain = " + name + ".poly\nend\n");
    expect_bad_input(dir, "mesh " + name + ".prm --out never", name + ".poly");
    expect_bad_input(dir, "mesh " + name + ".prm --out never", needle);
  }
}

TEST(Driver, MeshFaultsAreNamed) {
  const auto dir = test::temp_dir();
  const std::vector<Point2> v = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {2, 0.5}};
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"inverted", medit2d(v, {{1, 2, 3}, {1, 4, 3}}),
       "inverted.mesh: invalid mesh: triangle 1 is inverted"},
      {"degenerate", medit2d({{0, 0}, {1, 0}, {2, 0}, {0, 1}}, {{1, 2, 4}, {2, 3, 4}, {1, 3, 2}}),
       "is degenerate (collinear vertices"},
      {"duplicated", medit2d({v[0], v[1], v[2], v[3]}, {{1, 2, 3}, {1, 3, 4}, {3, 1, 2}}),
       "triangles 0 and 2 are duplicates"},
      {"fan",
       medit2d({{0, 0}, {1, 0}, {0.5, 1}, {0.5, -1}, {1.5, 0.5}},
               {{1, 2, 3}, {2, 1, 4}, {1, 2, 5}}),
       "edge (0, 1) is shared by 3 triangles (non-manifold)"},
      {"range", medit2d(v, {{1, 2, 9}}), "range.mesh:12: triangle vertex = 9 outside [1, 5]"},
      {"text", "MeshVersionFormatted 2\nDimension 2\nVertices\n1\n0 zero 1\n",
       "text.mesh:5: expected a number (vertex y), found 'zero'"},
  };
  for (const auto& [name, text, needle] : cases) {
    test::write_text(dir / (name + ".mesh"), text);
    expect_bad_input(dir, "convert " + name + ".mesh never.msh", needle, "never.msh");
  }
  // 3D: a tetrahedron and its mirror image overlap across their common face.
  test::write_text(dir / "overlap3d.mesh",
                   "MeshVersionFormatted 2\nDimension 3\nVertices\n5\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 "
                   "0 1 0\n0.1 0.1 0.5 0\n"
                   "Tetrahedra\n2\n1 2 3 4 1\n1 2 3 5 1\nEnd\n");
  expect_bad_input(dir, "convert overlap3d.mesh never.mesh", "overlap across face (0, 1, 2)",
                   "never.mesh");
}

TEST(Driver, MetricAndExpressionFaultsAreNamed) {
  const auto dir = test::temp_dir();
  ASSERT_EQ(run_coadapt(dir, "mesh " + problem("poisson") + " --out in.mesh").status, 0);
  const int nv = read_medit_mesh((dir / "in.mesh").string()).n_vertices();
  for (const auto& [name, bad] :
       std::vector<std::pair<std::string, std::string>>{{"nan", "nan"}, {"inf", "inf"}}) {
    std::ostringstream o;
    o << "MeshVersionFormatted 2\nDimension 2\nSolAtVertices\n" << nv << "\n1 3\n";
    for (int v = 0; v < nv; ++v) o << (v == 4 ? bad : "1") << " 0 1\n";
    test::write_text(dir / (name + ".sol"), o.str());
    expect_bad_input(dir,
                     "remesh --mesh in.mesh --metric " + name + ".sol --out never.mesh --quiet",
                     name + ".sol:10: vertex 5: solution value is not finite", "never.mesh");
  }
  // Wrong count, 3D metric on a 2D mesh.
  expect_bad_input(dir, "remesh --mesh in.mesh --metric-expr '1; 0; x' --out never.mesh --quiet",
                   "--metric-expr: tensor (1, 0, 0) at (", "never.mesh");
  VertexField f3{3, std::vector<double>(6 * nv, 0.0), 3};
  write_medit_sol(f3, (dir / "m3.sol").string());
  expect_bad_input(dir, "remesh --mesh in.mesh --metric m3.sol --out never.mesh --quiet",
                   "m3.sol: a 3D metric (Dimension 3) for a 2D mesh", "never.mesh");
  // Expressions: unparsable, and NaN where evaluated.
  test::write_text(dir / "nan.prm", "subsection Problem\n  set rhs = sqrt(x - 0.5)\nend\n");
  expect_bad_input(dir, "solve nan.prm --output never",
                   "Problem/rhs: 'sqrt(x - 0.5)' evaluates to NaN at (");
  test::write_text(dir / "parse.prm", "subsection Problem\n  set exact solution = x +* y\nend\n");
  expect_bad_input(dir, "solve parse.prm --output never",
                   "Problem/exact solution: cannot parse 'x +* y'");
}

TEST(Driver, ImpossibleParametersAreRefused) {
  const auto dir = test::temp_dir();
  test::write_text(dir / "ok.prm", "subsection Adaptation\n  set cycles = 3\nend\n");
  expect_bad_input(dir, "adapt ok.prm --set 'Adaptation/initial complexity=0' --output never",
                   "Adaptation/initial complexity = 0 must be > 0");
  expect_bad_input(
      dir,
      "adapt ok.prm --set 'Adaptation/complexity growth=1e6' --set Adaptation/cycles=8 --output "
      "never",
      "Adaptation: the last cycle's target (initial complexity × complexity growth^(cycles−1))");
  expect_bad_input(
      dir, "adapt ok.prm --set 'Adaptation/h min=0.5' --set 'Adaptation/h max=0.1' --output never",
      "Adaptation/h min = 0.5 must be smaller than h max = 0.1");
  expect_bad_input(dir, "solve ok.prm --set Adaptation/cycles=15 --output never",
                   "Adaptation/cycles: 14 uniform refinements");
  ASSERT_EQ(run_coadapt(dir, "mesh ok.prm --out in.mesh").status, 0);
  expect_bad_input(
      dir, "remesh --mesh in.mesh --size-expr '0.1; 0.1; 0' --hmin 0.2 --hmax 0.1 --out never.mesh",
      "--hmin 0.2 is larger than --hmax 0.1", "never.mesh");
  expect_bad_input(
      dir, "remesh --mesh in.mesh --size-expr '0.1; 0.1; 0' --vertices 1e13 --out never.mesh",
      "--vertices: about 1e+13 vertices would need", "never.mesh");
  expect_bad_input(
      dir, "remesh --mesh in.mesh --size-expr '1e-9; 1e-9; 0' --out never.mesh",
      "the metric (complexity 1e+18; bound it with --hmin or scale it with --vertices)",
      "never.mesh");
  expect_bad_input(
      dir, "remesh --mesh in.mesh --size-expr '0.1; 0.1; 0' --gradation 0.5 --out never.mesh",
      "--gradation: 0.5 must be > 1", "never.mesh");
}

TEST(Driver, SolverBreakdownKeepsAFiniteResult) {
  // An indefinite operator (−Δu − 200u): CG cannot solve it. The run ends
  // with status 2, the report names the solver status, and the written
  // solution is finite (the best iterate, not NaNs).
  const auto dir = test::temp_dir();
  test::write_text(
      dir / "indefinite.prm",
      "subsection Problem\n  set reaction = -200\n  set rhs = 1\n  set exact solution =\nend\n"
      "subsection Adaptation\n  set cycles = 2\nend\n");
  const Outcome r = run_coadapt(dir, "solve indefinite.prm --output res --quiet");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("did not converge"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(slurp(dir / "res" / "report.json"));
  const std::string status = j["cycles"][0]["solver"]["status"];
  EXPECT_TRUE(status == "not converged" || status == "breakdown") << status;
  const VertexField u =
      read_medit_sol((dir / "res" / "cycle-0.sol").string());  // the reader rejects NaN
  EXPECT_GT(u.n_vertices(), 0);
}

TEST(Driver, AdaptTwiceGivesIdenticalFiles) {
  // Same input, same output: tables and reports without their timing
  // columns/keys, meshes and solutions byte for byte.
  const auto dir = test::temp_dir();
  const std::string args =
      " --set Adaptation/cycles=4 --set 'Adaptation/initial complexity=300' --quiet --output ";
  ASSERT_EQ(run_coadapt(dir, "adapt " + problem("boundary-layer") + args + "a").status, 0);
  ASSERT_EQ(run_coadapt(dir, "adapt " + problem("boundary-layer") + args + "b").status, 0);
  for (const std::string sub : {"", "error-only/"})
    for (int k = 0; k < 4; ++k)
      for (const char* ext : {".mesh", ".sol"}) {
        const std::string f = sub + "cycle-" + std::to_string(k) + ext;
        EXPECT_EQ(slurp(dir / "a" / f), slurp(dir / "b" / f)) << f;
      }
  // table.csv without the columns whose name says they are times.
  const auto strip_csv = [](const std::string& text) {
    std::istringstream in(text);
    std::string line, out;
    std::vector<bool> keep;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream ls(line);
      std::string c;
      while (std::getline(ls, c, ',')) cells.push_back(c);
      if (keep.empty())
        for (const auto& h : cells)
          keep.push_back(h.find("_s") == std::string::npos && h.find("time") == std::string::npos);
      for (std::size_t i = 0; i < cells.size() && i < keep.size(); ++i)
        if (keep[i]) out += cells[i] + ",";
      out += "\n";
    }
    return out;
  };
  const std::string ta = strip_csv(slurp(dir / "a" / "table.csv"));
  EXPECT_EQ(ta, strip_csv(slurp(dir / "b" / "table.csv")));
  EXPECT_GT(ta.size(), 100u);
  // report.json without times (and the time ratios of the comparison) and
  // memory, measurements both.
  const auto ends_with = [](const std::string& k, const std::string& e) {
    return k.size() >= e.size() && k.compare(k.size() - e.size(), e.size(), e) == 0;
  };
  const std::function<void(nlohmann::json&)> strip = [&](nlohmann::json& j) {
    if (j.is_object()) {
      for (auto it = j.begin(); it != j.end();) {
        const std::string& k = it.key();
        if (k == "times" || ends_with(k, "_s") || ends_with(k, "_time_ratio") ||
            k.rfind("peak_rss", 0) == 0)
          it = j.erase(it);
        else
          strip(*it++);
      }
    } else if (j.is_array()) {
      for (auto& e : j) strip(e);
    }
  };
  auto ja = nlohmann::json::parse(slurp(dir / "a" / "report.json"));
  auto jb = nlohmann::json::parse(slurp(dir / "b" / "report.json"));
  strip(ja);
  strip(jb);
  EXPECT_EQ(ja.dump(1), jb.dump(1));
}

TEST(Driver, Solve3dWritesTetrahedralOutputs) {
  const auto dir = test::temp_dir();
  const Outcome r = run_coadapt(
      dir, "solve " + problem("poisson-3d") + " --set Adaptation/cycles=2 --output res --quiet");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f : {"table.md", "report.json", "convergence.svg", "cycle-1.mesh", "cycle-1.sol",
                        "cycle-1.vtu", "mesh-1.svg"})
    EXPECT_TRUE(fs::exists(dir / "res" / f)) << f;
  const auto j = nlohmann::json::parse(slurp(dir / "res" / "report.json"));
  EXPECT_EQ(j["dimension"], 3);
  const auto& c = j["cycles"][1];
  EXPECT_TRUE(c["mesh_quality"].contains("min_dihedral_deg"));
  const VolumeMesh m = read_volume_mesh((dir / "res" / "cycle-1.mesh").string());
  EXPECT_EQ(m.n_tetrahedra(), c["n_cells"].get<int>());
  EXPECT_EQ(read_medit_sol((dir / "res" / "cycle-1.sol").string()).n_vertices(), m.n_vertices());
  EXPECT_NE(slurp(dir / "res" / "cycle-1.vtu").find("NumberOfCells"), std::string::npos);

  // The 3D loop from the command line: co-adapted beside the fair
  // error-only loop, its tables, files and the comparison.
  const Outcome ad = run_coadapt(
      dir, "adapt " + problem("poisson-3d") +
               " --set Adaptation/cycles=3 --set 'Adaptation/initial complexity=800' --output "
               "ad --quiet");
  ASSERT_EQ(ad.status, 0) << ad.err;
  const auto aj = nlohmann::json::parse(slurp(dir / "ad" / "report.json"));
  EXPECT_EQ(aj["dimension"], 3);
  EXPECT_EQ(aj["cycles"].size(), 3u);
  EXPECT_TRUE(fs::exists(dir / "ad" / "cycle-2.vtu"));
  EXPECT_TRUE(fs::exists(dir / "ad" / "comparison.md"));
  EXPECT_TRUE(fs::exists(dir / "ad" / "error-only" / "report.json"));
  EXPECT_TRUE(fs::exists(dir / "ad" / "work-precision.svg"));
  ASSERT_TRUE(aj.contains("comparison"));
  EXPECT_EQ(aj["comparison"]["baseline"]["stopping"], "balanced");
  EXPECT_TRUE(aj["comparison"]["baseline"]["warm_start"].get<bool>());
  EXPECT_NE(aj["cycles"][1]["coadaptation"]["decision"].get<std::string>(), "error-only");

  const Outcome mesh = run_coadapt(dir, "mesh " + problem("fichera") + " --out f.mesh");
  ASSERT_EQ(mesh.status, 0) << mesh.err;
  EXPECT_NEAR(read_volume_mesh((dir / "f.mesh").string()).volume(), 7.0, 1e-9);

  // The 3D remesher and the metric figures of quality, file to file.
  const Outcome rm =
      run_coadapt(dir,
                  "remesh --mesh f.mesh --out g.mesh --json g.json --quiet --metric-expr "
                  "'1/0.2^2; 0; 0; 1/0.4^2; 0; 1/0.4^2'");
  ASSERT_EQ(rm.status, 0) << rm.err;
  const auto g = nlohmann::json::parse(slurp(dir / "g.json"));
  EXPECT_GT(g["unit_edge_fraction"].get<double>(), 0.8);
  const VolumeMesh gm = read_volume_mesh((dir / "g.mesh").string());
  EXPECT_NEAR(gm.volume(), 7.0, 1e-9);
  EXPECT_EQ(gm.n_tetrahedra(), g["n_tetrahedra"].get<int>());
  // --vertices: the metric scaled to a count, corrected by what a remesh
  // delivered, then made exact by splits or collapses.
  const Outcome nv = run_coadapt(
      dir,
      "remesh --mesh f.mesh --out n.mesh --json n.json --quiet --vertices 3000 --size-expr 0.2");
  ASSERT_EQ(nv.status, 0) << nv.err;
  const auto n = nlohmann::json::parse(slurp(dir / "n.json"));
  EXPECT_EQ(n["n_vertices"].get<int>(), 3000);
  EXPECT_EQ(read_volume_mesh((dir / "n.mesh").string()).n_vertices(), 3000);
  EXPECT_TRUE(n.contains("count_adjustment"));
  const Outcome q = run_coadapt(dir, "quality --mesh g.mesh --size-expr 0.3 --json q.json");
  ASSERT_EQ(q.status, 0) << q.err;
  EXPECT_TRUE(nlohmann::json::parse(slurp(dir / "q.json")).contains("metric"));
}

TEST(Driver, Bad3dInputExitsOneWithOneLine) {
  const auto dir = test::temp_dir();
  // A cube surface with one face missing: not closed.
  test::write_text(dir / "open.off",
                   "OFF\n8 5 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
                   "4 0 3 2 1\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n");
  test::write_text(dir / "open.prm", "subsection Problem\n  set domain = open.off\nend\n");
  test::write_text(dir / "spd.prm",
                   "subsection Problem\n  set domain = box(0,1,0,1,0,1)\n"
                   "  set diffusion = 1; 2; 0; 1; 0; 1\nend\n"
                   "subsection Adaptation\n  set cycles = 1\nend\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"solve open.prm", "not closed"},
      {"solve spd.prm", "Problem/diffusion is not symmetric positive definite at ("},
      {"adapt " + problem("poisson-3d") + " --set Discretization/degree=2", "P1 for now"},
  };
  const auto cube = (dir / "cube.mesh").string();
  write_medit_volume_mesh(structured_box(2, 2, 2, {0, 1, 0, 1, 0, 1}), cube);
  const std::vector<std::pair<std::string, std::string>> remesh_cases = {
      {"remesh --mesh cube.mesh --out o.mesh --metric-expr '1; 0; 1'",
       "needs six expressions m11; m12; m13; m22; m23; m33 of x, y, z (found 3: a 2D metric)"},
      {"remesh --mesh cube.mesh --out o.mesh --size-expr 'z - 0.5'", "must be > 0"},
      {"remesh --mesh cube.mesh --out o.mesh --metric-expr '1; 2; 0; 1; 0; 1'",
       "is not symmetric positive definite"},
  };
  for (const auto& [args, needle] : remesh_cases) {
    SCOPED_TRACE(args);
    const Outcome r = run_coadapt(dir, args);
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "o.mesh"));
  }
  for (const auto& [args, needle] : cases) {
    SCOPED_TRACE(args);
    const Outcome r = run_coadapt(dir, args + " --output never --quiet");
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "never" / "report.json")) << "a report for bad input";
  }
}
