// bench_remesh3: the tetrahedral metric remesher beside mmg3d, from the
// shell, file to file, on the same input mesh and the same analytic metric.
//
//   bench_remesh3 [--cases shock,shell,rotated] [--cubes 16] [--scale 1] [--no-peers]
//
// Each case: the unit cube as a structured mesh of N³ Kuhn cubes, the metric
// given to `coadapt remesh --metric-expr` and, as a tensor .sol at the input
// vertices, to mmg3d (`mmg3d_O3` or `mmg3d` on the PATH, or $MMG3D). Both
// outputs are measured by `coadapt quality` against the analytic metric:
// edges of unit length, mean ratio in the metric, Euclidean slivers, and
// tetrahedra per second of the whole process. Prints a table; asserts
// nothing (benchmarks are not tests).
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench_shell.hpp"
#include "coadapt/mesh/expression.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/metric3.hpp"
#include "coadapt/mesh/volume_domain.hpp"

using namespace coadapt;
namespace fs = std::filesystem;

namespace {

struct Case {
  std::string name, expr;  ///< six muParser expressions of x, y, z
};

/// The three analytic metrics of the 3D targets, sizes divided by `scale`.
std::vector<Case> cases(double scale) {
  const auto num = [&](double h) {
    std::ostringstream o;
    o.precision(17);
    o << h / scale;
    return o.str();
  };
  std::vector<Case> out;
  // Planar shock: h_x = 0.002 + 2 (0.05 − 0.002) |x − ½|, h_y = h_z = 0.05.
  const std::string hx = "(" + num(0.002) + "+2*(" + num(0.05) + "-" + num(0.002) + ")*abs(x-0.5))";
  const std::string hs = num(0.05);
  out.push_back({"shock", "1/" + hx + "^2; 0; 0; 1/" + hs + "^2; 0; 1/" + hs + "^2"});
  // Spherical shell of radius 0.3 about the centre: radial size 0.003 at the
  // shell growing to 0.05, tangential 0.05.
  const std::string r = "sqrt((x-0.5)^2+(y-0.5)^2+(z-0.5)^2+1e-12)";  // defined at the centre
  const std::string hr =
      "(" + num(0.003) + "+2*(" + num(0.05) + "-" + num(0.003) + ")*abs(" + r + "-0.3))";
  const std::string a = "(1/" + hr + "^2-1/" + hs + "^2)", iso = "1/" + hs + "^2";
  const std::string n[3] = {"(x-0.5)/" + r, "(y-0.5)/" + r, "(z-0.5)/" + r};
  auto entry = [&](int i, int j) {
    return a + "*" + n[i] + "*" + n[j] + (i == j ? "+" + iso : std::string());
  };
  out.push_back({"shell", entry(0, 0) + "; " + entry(0, 1) + "; " + entry(0, 2) + "; " +
                              entry(1, 1) + "; " + entry(1, 2) + "; " + entry(2, 2)});
  // Rotated anisotropy: size 0.01 along d = (cos θ, sin θ, 0), θ = π x,
  // 0.08 across it and along z.
  const std::string c = "cos(pi*x)", s = "sin(pi*x)";
  const std::string l1 = "1/" + num(0.01) + "^2", l2 = "1/" + num(0.08) + "^2";
  out.push_back({"rotated", l1 + "*" + c + "^2+" + l2 + "*" + s + "^2; (" + l1 + "-" + l2 + ")*" +
                                c + "*" + s + "; 0; " + l1 + "*" + s + "^2+" + l2 + "*" + c +
                                "^2; 0; " + l2});
  return out;
}

double run(const std::string& cmd) { return bench::run_timed(cmd, "bench_remesh3"); }

std::string peer() { return bench::find_peer("MMG3D", {"mmg3d_O3", "mmg3d"}); }

nlohmann::json quality(const std::string& mesh, const std::string& expr, const fs::path& dir) {
  const std::string json = (dir / "q.json").string();
  if (run(std::string(COADAPT_BINARY) + " quality --mesh " + mesh + " --metric-expr '" + expr +
          "' --json " + json + " > /dev/null") < 0)
    return {};
  std::ifstream in(json);
  return nlohmann::json::parse(in);
}

}  // namespace

int main(int argc, char** argv) {
  std::string which = "shock,shell,rotated";
  int cubes = 16;
  double scale = 1;
  bool peers = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--cases" && i + 1 < argc)
      which = argv[++i];
    else if (a == "--cubes" && i + 1 < argc)
      cubes = std::stoi(argv[++i]);
    else if (a == "--scale" && i + 1 < argc)
      scale = std::stod(argv[++i]);
    else if (a == "--no-peers")
      peers = false;
    else {
      std::fprintf(stderr,
                   "usage: bench_remesh3 [--cases shock,shell,rotated] [--cubes N] [--scale S] "
                   "[--no-peers]\n");
      return 1;
    }
  }
  const fs::path dir = fs::temp_directory_path() / ("bench_remesh3-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const VolumeMesh in = structured_box(cubes, cubes, cubes, {0, 1, 0, 1, 0, 1});
  const std::string input = (dir / "in.mesh").string();
  write_medit_volume_mesh(in, input);
  const std::string mmg = peers ? peer() : "";
  std::printf("bench_remesh3: unit cube, %d^3 Kuhn cubes (%d vertices, %d tetrahedra); peer: %s\n",
              cubes, in.n_vertices(), in.n_tetrahedra(), mmg.empty() ? "none" : mmg.c_str());
  std::printf(
      "| case | tool | s | tets | tets/s | vertices / predicted | unit edges | q mean | q min | "
      "q < 0.1 | dihedral < 10 deg |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const Case& c : cases(scale)) {
    if (which.find(c.name) == std::string::npos) continue;
    const auto row = [&](const char* tool, double s, const nlohmann::json& q) {
      if (s < 0 || q.is_null()) {
        std::printf("| %s | %s | failed |\n", c.name.c_str(), tool);
        return;
      }
      const auto& m = q["metric"];
      const int tets = m["n_tetrahedra"];
      std::printf("| %s | %s | %.2f | %d | %.0f | %.3f | %.3f | %.3f | %.3f | %d | %.3f |\n",
                  c.name.c_str(), tool, s, tets, tets / s,
                  m["n_vertices"].get<double>() / m["expected_vertices"].get<double>(),
                  m["unit_edge_fraction"].get<double>(), m["quality_mean"].get<double>(),
                  m["quality_min"].get<double>(), m["quality_below_0_1"].get<int>(),
                  m["below_10_degrees_share"].get<double>());
      std::fflush(stdout);
    };
    const std::string out = (dir / (c.name + ".mesh")).string();
    const double s = run(std::string(COADAPT_BINARY) + " remesh --quiet --mesh " + input +
                         " --out " + out + " --metric-expr '" + c.expr + "' > /dev/null");
    row("coadapt", s, s < 0 ? nlohmann::json() : quality(out, c.expr, dir));
    if (mmg.empty()) continue;
    // The metric at the input vertices for mmg3d (MMG's .sol tensor order).
    const ExpressionList e(c.expr, 6, "metric", "", 3);
    VertexField sol;
    sol.type = 3;
    sol.dimension = 3;
    for (const auto& p : in.points)
      for (const double v : e.at(p)) sol.values.push_back(v);
    const std::string sol_path = (dir / "in.sol").string();
    write_medit_sol(sol, sol_path);
    const std::string mout = (dir / (c.name + "-mmg.mesh")).string();
    const double ms = run(mmg + " -v 0 -in " + input + " -sol " + sol_path + " -out " + mout +
                          " > /dev/null 2>&1");
    row("mmg3d", ms, ms < 0 ? nlohmann::json() : quality(mout, c.expr, dir));
  }
  fs::remove_all(dir);
  return 0;
}
