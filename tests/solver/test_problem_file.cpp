// The problem file: defaults, overrides, JSON, and every kind of bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "coadapt/mesh/mesh.hpp"
#include "coadapt/solver/parameters.hpp"
#include "coadapt/solver/problem.hpp"
#include "test_util.hpp"

using namespace coadapt;

TEST(ProblemFile, DefaultsAndOverrides) {
  const ProblemFile f =
      parse_problem_text("", "empty.prm", {"Discretization/degree=2", "Solver/type=cg-ic"});
  EXPECT_EQ(f.discretization.degree, 2);
  EXPECT_EQ(f.solver.type, SolverType::CgIc);
  EXPECT_DOUBLE_EQ(f.solver.tolerance, 1e-10);
  EXPECT_EQ(f.adaptation.cycles, 8);
  EXPECT_EQ(f.problem.domain, "square(0,1,0,1)");
  EXPECT_GT(f.entries.size(), 30u);
  EXPECT_EQ(f.entries.front().first, "Problem/domain");
}

TEST(ProblemFile, ReadsEveryShippedProblem) {
  for (const char* name : {"smooth-aniso", "poisson", "variable-aniso", "lshape", "peak",
                           "boundary-layer", "wavefront-mild", "internal-layer", "dmp-aniso"}) {
    SCOPED_TRACE(name);
    const ProblemFile f = read_problem_file(test::problems_dir() + "/" + name + ".prm");
    const Problem p(f.problem);
    // Every shipped problem with an exact solution has f consistent with it:
    // checked by the convergence tests; here, only that everything evaluates.
    EXPECT_TRUE(std::isfinite(p.rhs(Point2{0.3, 0.7})));
  }
}

// −∇·(K∇u) + cu = f for every shipped problem with an exact solution, by
// finite differences of u (fluxes K∇u at half steps) at the initial mesh's
// triangle centroids. Where two step sizes disagree, u is not smooth there
// (a singular point, a line where derivatives jump): those points are
// skipped, and most must remain.
namespace {
/// −∇·(K∇u) + c u = f at the tetrahedra's centroids by nested central
/// differences, as the 2D check below.
void check_rhs_3d(const Problem& p, const VolumeMesh& mesh) {
  const auto lhs = [&](const Point3& x, double h) {
    const auto shifted = [](Point3 y, int d, double s) {
      y[d] += s;
      return y;
    };
    const auto flux = [&](const Point3& y, int d) {  // (K∇u)_d at y
      double g[3];
      for (int i = 0; i < 3; ++i)
        g[i] =
            (p.exact_solution(shifted(y, i, h / 2)) - p.exact_solution(shifted(y, i, -h / 2))) / h;
      const auto k = p.diffusion(y);  // k11 k12 k13 k22 k23 k33
      const double K[3][3] = {{k[0], k[1], k[2]}, {k[1], k[3], k[4]}, {k[2], k[4], k[5]}};
      return K[d][0] * g[0] + K[d][1] * g[1] + K[d][2] * g[2];
    };
    double div = 0;
    for (int d = 0; d < 3; ++d)
      div += (flux(shifted(x, d, h / 2), d) - flux(shifted(x, d, -h / 2), d)) / h;
    return -div + p.reaction(x) * p.exact_solution(x);
  };
  int checked = 0, skipped = 0;
  for (int t = 0; t < mesh.n_tetrahedra(); t += 7) {
    Point3 x{0, 0, 0};
    for (const int v : mesh.tetrahedra[t])
      for (int i = 0; i < 3; ++i) x[i] += mesh.points[v][i] / 4;
    const double a = lhs(x, 2e-3), b = lhs(x, 1e-3), f_x = p.rhs(x);
    const double scale = std::max({1.0, std::abs(f_x), std::abs(b)});
    if (std::abs(a - b) > 1e-3 * scale) {
      ++skipped;
      continue;
    }
    ++checked;
    EXPECT_NEAR(b, f_x, 1e-3 * scale) << "at (" << x[0] << ", " << x[1] << ", " << x[2] << ")";
  }
  EXPECT_GT(checked, 3 * skipped) << checked << " checked, " << skipped << " skipped";
}
}  // namespace

TEST(ProblemFile, RightHandSidesMatchTheExactSolutions) {
  for (const auto& entry : std::filesystem::directory_iterator(test::problems_dir())) {
    if (entry.path().extension() != ".prm") continue;
    const std::string name = entry.path().stem().string();
    SCOPED_TRACE(name);
    const ProblemFile f = read_problem_file(entry.path().string());
    const Problem p(f.problem);
    if (!p.has_exact_solution()) continue;
    if (p.dimension() == 3) {
      check_rhs_3d(p, initial_volume_mesh(f));
      continue;
    }
    const Mesh mesh = initial_mesh(f);
    const auto lhs = [&](const Point2& x, double h) {
      const auto flux = [&](const Point2& y, int d) {  // (K∇u)_d at y
        const double ux = (p.exact_solution(Point2{y[0] + h / 2, y[1]}) -
                           p.exact_solution(Point2{y[0] - h / 2, y[1]})) /
                          h;
        const double uy = (p.exact_solution(Point2{y[0], y[1] + h / 2}) -
                           p.exact_solution(Point2{y[0], y[1] - h / 2})) /
                          h;
        const auto k = p.diffusion(y);
        return d == 0 ? k[0] * ux + k[1] * uy : k[1] * ux + k[2] * uy;
      };
      const double div = (flux({x[0] + h / 2, x[1]}, 0) - flux({x[0] - h / 2, x[1]}, 0)) / h +
                         (flux({x[0], x[1] + h / 2}, 1) - flux({x[0], x[1] - h / 2}, 1)) / h;
      return -div + p.reaction(x) * p.exact_solution(x);
    };
    int checked = 0, skipped = 0;
    for (const auto& t : mesh.triangles) {
      const Point2 x{(mesh.points[t[0]][0] + mesh.points[t[1]][0] + mesh.points[t[2]][0]) / 3,
                     (mesh.points[t[0]][1] + mesh.points[t[1]][1] + mesh.points[t[2]][1]) / 3};
      const double a = lhs(x, 2e-3), b = lhs(x, 1e-3), f_x = p.rhs(x);
      const double scale = std::max({1.0, std::abs(f_x), std::abs(b)});
      // Second-order differences: the error drops 4x with the step.
      if (std::abs(a - b) > 1e-3 * scale) {
        ++skipped;
        continue;
      }
      ++checked;
      EXPECT_NEAR(b, f_x, 1e-3 * scale) << "at (" << x[0] << ", " << x[1] << ")";
    }
    EXPECT_GT(checked, 3 * skipped) << checked << " checked, " << skipped << " skipped";
  }
}

TEST(ProblemFile, ExpressionsConstantsAndMarkers) {
  ProblemSpec s;
  s.constants = "a=2, b=a*pi";
  s.diffusion = "1+x; 0.5*a; 2+y";
  s.rhs = "x > 0.5 ? b : -b";
  s.exact_solution = "x*y";
  s.dirichlet_markers = "1, 3";
  s.neumann_markers = "2";
  const Problem p(s);
  const auto k = p.diffusion(Point2{0.5, 0.25});
  EXPECT_DOUBLE_EQ(k[0], 1.5);
  EXPECT_DOUBLE_EQ(k[1], 1.0);
  EXPECT_DOUBLE_EQ(k[2], 2.25);
  EXPECT_DOUBLE_EQ(p.rhs(Point2{0.75, 0}), 2 * M_PI);
  EXPECT_DOUBLE_EQ(p.rhs(Point2{0.25, 0}), -2 * M_PI);
  EXPECT_DOUBLE_EQ(p.dirichlet_value(Point2{0.5, 4}), 2.0);  // defaults to the exact solution
  const auto g = p.exact_gradient(Point2{0.5, 0.25});        // numerical: no exact gradient given
  EXPECT_NEAR(g[0], 0.25, 1e-9);
  EXPECT_NEAR(g[1], 0.5, 1e-9);
  EXPECT_TRUE(p.is_dirichlet(1));
  EXPECT_FALSE(p.is_dirichlet(2));
  EXPECT_TRUE(p.is_neumann(2));
  EXPECT_FALSE(p.is_dirichlet(4));
  EXPECT_FALSE(p.diffusion_isotropic());
}

TEST(ProblemFile, BadInputIsNamed) {
  const auto dir = test::temp_dir();
  auto file = [&](const char* name, const std::string& text) {
    return test::write_text(dir / name, text);
  };
  EXPECT_INPUT_ERROR(read_problem_file((dir / "none.prm").string()), "none.prm: no such file");
  EXPECT_INPUT_ERROR(
      read_problem_file(file("a.prm", "subsection Problem\n  set domian = lshape\nend\n")),
      "a.prm:2: No entry with name <domian>");
  EXPECT_INPUT_ERROR(
      read_problem_file(file("b.prm", "subsection Problem\n  set rhs = sin(pi*x\nend\n")),
      "b.prm: Problem/rhs: cannot parse 'sin(pi*x'");
  EXPECT_INPUT_ERROR(
      read_problem_file(file("c.prm", "subsection Problem\n  set domain = circle(1)\nend\n")),
      "c.prm: Problem/domain: unknown domain 'circle(1)'");
  EXPECT_INPUT_ERROR(
      read_problem_file(file("d.prm", "subsection Discretization\n  set degree = 3\nend\n")),
      "d.prm:2: The entry value 3 for the entry named degree does not match");
  EXPECT_INPUT_ERROR(
      read_problem_file(file("e.prm", "subsection Problem\n  set rhs = foo*x\nend\n")),
      "Problem/rhs: cannot parse 'foo*x'");
  EXPECT_INPUT_ERROR(
      read_problem_file(
          file("f.prm", "subsection Adaptation\n  set h min = 1\n  set h max = 0.5\nend\n")),
      "f.prm: Adaptation/h min = 1 must be smaller than h max = 0.5");
  EXPECT_INPUT_ERROR(read_problem_file(file(
                         "g.prm", "subsection Adaptation\n  set initial complexity = 0\nend\n")),
                     "Adaptation/initial complexity = 0 must be > 0");
  EXPECT_INPUT_ERROR(
      read_problem_file(file("h.prm", "subsection Mesh\n  set initial size = 0\nend\n")),
      "Mesh/initial size = 0 must be > 0");
  EXPECT_INPUT_ERROR(
      read_problem_file(file("i.prm", "subsection Problem\n  set diffusion = 1; 2\nend\n")),
      "expected 'K' or 'K11; K12; K22'");
  EXPECT_INPUT_ERROR(
      read_problem_file(file("j.prm", "subsection Problem\n  set constants = a\nend\n")),
      "Problem/constants: 'a' is not of the form name=value");
  EXPECT_INPUT_ERROR(read_problem_file(file("k.prm", "subsection Problem\n  set rhs = 0/0\nend\n")),
                     "Problem/rhs: '0/0' evaluates to");
  EXPECT_INPUT_ERROR(
      read_problem_file(file("l.prm", "subsection Problem\n  set dirichlet markers = 1,x\nend\n")),
      "Problem/dirichlet markers: 'x' is not a boundary marker");
  EXPECT_INPUT_ERROR(
      read_problem_file(file(
          "m.prm",
          "subsection Problem\n  set dirichlet markers = 1\n  set neumann markers = 1\nend\n")),
      "boundary marker 1 is both a Dirichlet and a Neumann marker");
  const auto ok = file("ok.prm", "");
  EXPECT_INPUT_ERROR(read_problem_file(ok, {"Foo/bar=1"}),
                     "--set 'Foo/bar=1': unknown parameter 'Foo/bar'");
  EXPECT_INPUT_ERROR(read_problem_file(ok, {"Solver/tolerance=abc"}),
                     "--set 'Solver/tolerance=abc': The string <abc>");
  EXPECT_INPUT_ERROR(read_problem_file(ok, {"novalue"}), "expected Subsection/key=value");
}

TEST(ProblemFile, NaNAtAPointNamesThePoint) {
  ProblemSpec s;
  s.rhs = "log(x - 0.25)";
  const Problem p(s);
  EXPECT_NO_THROW(p.rhs(Point2{0.5, 0.5}));
  EXPECT_INPUT_ERROR(p.rhs(Point2{0.125, 0.5}), "Problem/rhs: 'log(x - 0.25)' evaluates to");
  EXPECT_INPUT_ERROR(p.rhs(Point2{0.125, 0.5}), "NaN at (0.125, 0.5)");
}

TEST(ProblemFile, JsonInput) {
  const auto dir = test::temp_dir();
  const auto path = test::write_text(dir / "p.json", R"({
  "Problem": { "domain": "lshape", "rhs": "1" },
  "Discretization": { "degree": "2" }
})");
  const ProblemFile f = read_problem_file(path);
  EXPECT_EQ(f.problem.domain, "lshape");
  EXPECT_EQ(f.discretization.degree, 2);
}

TEST(ProblemFile, PrintedParametersAreAValidProblemFile) {
  const auto dir = test::temp_dir();
  const std::string doc = parameter_documentation();
  EXPECT_NE(doc.find("# range: one of 1|2"), std::string::npos);
  EXPECT_NE(doc.find("set tolerance = 1e-10"), std::string::npos);
  const ProblemFile f = read_problem_file(test::write_text(dir / "all.prm", doc));
  EXPECT_EQ(f.adaptation.cycles, 8);
}

// Options are declared once: the documented defaults are the option structs'
// in-class defaults, and reading them (an empty file, or the documentation
// listing itself, which is a problem file) gives back exactly those values.
TEST(ProblemFile, DocumentedDefaultsAreTheStructDefaults) {
  const auto defaults = coadapt::parameter_values(coadapt::ProblemFile{});
  const std::string doc = coadapt::parameter_documentation();
  std::map<std::string, std::string> documented;
  std::istringstream in(doc);
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.rfind("subsection ", 0) == 0) section = line.substr(11);
    const auto set = line.find("  set ");
    if (set != 0) continue;
    const auto eq = line.find(" = ");
    documented[section + "/" + line.substr(6, eq - 6)] = line.substr(eq + 3);
  }
  ASSERT_EQ(documented.size(), defaults.size());
  for (const auto& [key, value] : defaults) EXPECT_EQ(documented.at(key), value) << key;
  EXPECT_EQ(coadapt::parameter_values(coadapt::parse_problem_text("", "empty.prm")), defaults);
  EXPECT_EQ(coadapt::parameter_values(coadapt::parse_problem_text(doc, "documentation.prm")),
            defaults);
}

// The problem-file syntax (deal.II ParameterHandler's): comments, continued
// lines, and each structural fault named with its line.
TEST(ProblemFile, SyntaxOfTheTextFormat) {
  const coadapt::ProblemFile f = coadapt::parse_problem_text(
      "# a comment\nsubsection Problem\n  set rhs = 1 + \\\n      2*x   # trailing comment\nend\n"
      "subsection Adaptation\n  set h min=0.001\n  set norm = H1\nend\n",
      "s.prm");
  EXPECT_EQ(f.problem.rhs, "1 + 2*x");
  EXPECT_DOUBLE_EQ(f.adaptation.h_min, 0.001);
  EXPECT_EQ(f.adaptation.norm, "H1");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"subsection Nope\nend\n", "t.prm:1: There is no subsection with name <Nope>"},
      {"subsection Problem\n  set rhs = 1\n", "t.prm: subsection <Problem> has no 'end'"},
      {"end\n", "t.prm:1: 'end' without a subsection"},
      {"set rhs = 1\n", "t.prm:1: 'set' outside a subsection"},
      {"subsection Problem\n  set rhs\nend\n", "t.prm:2: expected 'set key = value'"},
      {"subsection Problem\n  rhs = 1\nend\n", "t.prm:2: expected 'subsection', 'set' or 'end'"},
      {"subsection Problem\nsubsection Mesh\nend\nend\n",
       "t.prm:2: subsection <Mesh> inside subsection <Problem>"},
      {"subsection Adaptation\n  set cycles = 2.5\nend\n",
       "t.prm:2: The entry value 2.5 for the entry named cycles"},
      {"subsection Adaptation\n  set cycles = 0\nend\n", "an integer in [1, 100]"},
      {"subsection Co-adaptation\n  set enabled = maybe\nend\n", "named enabled does not match"},
  };
  for (const auto& [text, needle] : bad)
    EXPECT_INPUT_ERROR(coadapt::parse_problem_text(text, "t.prm"), needle);
}

TEST(ProblemFile, JsonNumbersAndBadJson) {
  const auto dir = test::temp_dir();
  const auto ok = test::write_text(
      dir / "n.json",
      R"({"Adaptation": {"cycles": 3, "h min": 1e-4}, "Co-adaptation": {"enabled": false}})");
  const coadapt::ProblemFile f = coadapt::read_problem_file(ok);
  EXPECT_EQ(f.adaptation.cycles, 3);
  EXPECT_DOUBLE_EQ(f.adaptation.h_min, 1e-4);
  EXPECT_FALSE(f.coadaptation.enabled);
  EXPECT_INPUT_ERROR(coadapt::read_problem_file(test::write_text(dir / "b.json", "{\"Problem\": ")),
                     "b.json: not valid JSON");
  EXPECT_INPUT_ERROR(coadapt::read_problem_file(
                         test::write_text(dir / "k.json", R"({"Problem": {"domian": "x"}})")),
                     "k.json: No entry with name <domian>");
  EXPECT_INPUT_ERROR(
      coadapt::read_problem_file(test::write_text(dir / "s.json", R"({"Nope": {}})")),
      "There is no subsection with name <Nope>");
}
