// bench_surfmesh: the ACVT surface mesher beside mmgs, from the shell, file
// to file, on the same triangulated input and the same size.
//
//   bench_surfmesh [--cases torus,sphere,ellipsoid,saddle,chordal,coin] [--scale 1] [--no-peers]
//
// Each case is a fine triangulation of an analytic surface (the torus of
// 96k triangles, R = 1, r = 0.3, as in the mmgs figures of the surface
// issue), given to `coadapt surfmesh INPUT --size-expr h` and to mmgs
// (`mmgs_O3` or `mmgs` on the PATH, or $MMGS) with `-hsiz h -hausd 0.1`.
// Both outputs are measured in this program against the analytic surface
// and the size: edges within [h/√2, √2 h], metric quality, minimum angle,
// Hausdorff distance, genus, and the whole process's time. The chordal
// case gives both the deviation ε (coadapt --chordal, mmgs -hausd). The coin
// is a CAD export's round solid, faces fanned into 5,000 needles each,
// measured against itself. Prints a table; asserts nothing (benchmarks are
// not tests).
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_shell.hpp"
#include "coadapt/mesh/surfmesh.hpp"
#include "mesh/tet_surfaces.hpp"

using namespace coadapt;
namespace fs = std::filesystem;

namespace {

/// The torus (R, r) as a (u, v) grid of nu × nv quads, two triangles each.
Surface torus_grid(double big, double r, int nu, int nv) {
  Surface s;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
      s.points.push_back({(big + r * std::cos(v)) * std::cos(u),
                          (big + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
    }
  const auto id = [&](int i, int j) { return (j % nv) * nu + (i % nu); };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      s.triangles.push_back({a, b, c});
      s.triangles.push_back({a, c, d});
    }
  s.refs.assign(s.triangles.size(), 1);
  return s;
}

Surface saddle_grid(double l, int n) {
  Surface s;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -l + 2 * l * i / n, y = -l + 2 * l * j / n;
      s.points.push_back({x, y, x * x - y * y});
    }
  const auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      s.triangles.push_back({a, c, b});
      s.triangles.push_back({a, d, c});
    }
  s.refs.assign(s.triangles.size(), 1);
  return s;
}

double run(const std::string& cmd) { return bench::run_timed(cmd, "bench_surfmesh"); }

std::string peer() { return bench::find_peer("MMGS", {"mmgs_O3", "mmgs"}); }

struct Case {
  std::string name, shape;  ///< shape: the analytic surface measured against ("": the input)
  Surface input;
  double h, chordal;
};

void row(const char* who, const Case& c, double seconds, const Surface& out,
         const SurfaceGeometry& g) {
  const MetricFunction3 metric = [&](const Point3&) { return isotropic3(c.h); };
  const SurfMeshQuality q = measure_surface(out, g, metric);
  const auto b = g.box();
  const double diagonal = std::hypot(b[1] - b[0], b[3] - b[2], b[5] - b[4]);
  std::printf("%-9s %-7s %7.2f %8d %6d %9.3f %7.3f %7.3f %6.1f %9.2e %9.2e\n", c.name.c_str(), who,
              seconds, q.vertices, q.genus, c.chordal > 0 ? NAN : q.unit_edge_share,
              c.chordal > 0 ? NAN : q.quality_mean, c.chordal > 0 ? NAN : q.quality_min,
              q.angle_min_deg, q.hausdorff, q.hausdorff * diagonal);
}

}  // namespace

int main(int argc, char** argv) {
  std::string which = "torus,sphere,ellipsoid,saddle,chordal,coin";
  double scale = 1;
  bool peers = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--cases" && i + 1 < argc)
      which = argv[++i];
    else if (a == "--scale" && i + 1 < argc)
      scale = std::atof(argv[++i]);
    else if (a == "--no-peers")
      peers = false;
    else {
      std::fprintf(stderr,
                   "usage: bench_surfmesh [--cases torus,sphere,ellipsoid,saddle,chordal,coin] "
                   "[--scale S] [--no-peers]\n");
      return 1;
    }
  }
  const std::string mmgs = peers ? peer() : "";
  std::printf("bench_surfmesh: whole process from the shell, same input file; peer: %s\n",
              mmgs.empty() ? "none (mmgs not found; set MMGS)" : mmgs.c_str());
  Surface ellipsoid = test::sphere_surface({0, 0, 0}, 1, 6);
  for (auto& p : ellipsoid.points) p = {p[0], 0.5 * p[1], 0.1 * p[2]};
  std::vector<Case> cases = {
      {"torus", "torus(1,0.3)", torus_grid(1, 0.3, 400, 120), 0.04 / scale, 0},
      {"sphere", "sphere(1)", test::sphere_surface({0, 0, 0}, 1, 6), 0.05 / scale, 0},
      {"ellipsoid", "ellipsoid(1,0.5,0.1)", ellipsoid, 0.03 / scale, 0},
      {"saddle", "saddle(1)", saddle_grid(1, 200), 0.04 / scale, 0},
      {"chordal", "torus(1,0.3)", torus_grid(1, 0.3, 400, 120), 0, 1e-3 / scale},
      {"coin", "", test::needle_coin(5000, 0.2), 0.05 / scale, 0},
  };
  const fs::path dir = fs::temp_directory_path() / "coadapt_bench_surfmesh";
  fs::create_directories(dir);
  std::printf("%-9s %-7s %7s %8s %6s %9s %7s %7s %6s %9s %9s\n", "case", "mesher", "time_s",
              "vertices", "genus", "unit_len", "q_mean", "q_min", "ang_min", "hausd_rel",
              "hausd_abs");
  for (const Case& c : cases) {
    if (which.find(c.name) == std::string::npos) continue;
    const auto geometry =
        c.shape.empty() ? triangulated_geometry(c.input, c.name) : shape_geometry(c.shape);
    const std::string in = (dir / (c.name + "_in.mesh")).string();
    write_surface(c.input, in);
    const std::string out = (dir / (c.name + "_coadapt.mesh")).string();
    const std::string size = c.chordal > 0 ? "--chordal " + std::to_string(c.chordal)
                                           : "--size-expr " + std::to_string(c.h);
    const double t = run(std::string(COADAPT_BINARY) + " surfmesh " + in + " " + size + " --out " +
                         out + " --quiet");
    if (t >= 0) row("coadapt", c, t, read_surface(out), *geometry);
    if (mmgs.empty()) continue;
    const std::string mout = (dir / (c.name + "_mmgs.mesh")).string();
    const std::string mopt = c.chordal > 0 ? "-hausd " + std::to_string(c.chordal)
                                           : "-hsiz " + std::to_string(c.h) + " -hausd 0.1";
    const double tm = run(mmgs + " -in " + in + " -out " + mout + " " + mopt + " > /dev/null");
    if (tm >= 0) row("mmgs", c, tm, read_surface(mout), *geometry);
  }
  std::printf(
      "unit_len: edges within [h/sqrt2, sqrt2 h]; q: 4 sqrt3 area / sum l^2 in the size's metric; "
      "hausd: both ways, relative to the bounding-box diagonal and absolute\n");
  return 0;
}
