// Remesher benchmark: the analytic metrics of docs/benchmarks.md (linear-2d,
// circle) at several sizes, from a coarse structured background mesh, one
// thread. Prints the docs/benchmarks.md measures and throughput per run. Where
// FreeFem++ is installed (Debian freefem++), each case also runs FreeFem's
// BAMG `adaptmesh` on the same analytic metric (from square(20, 20), four
// adaptmesh passes re-evaluating the metric on the new mesh, no metric
// smoothing: ratio=0) and its mesh is measured with the same code.
//
//   bench_remesh [--sizes small|medium|all] [--acvt N] [--smooth N] [--method lloyd|lbfgs]
//   [--no-freefem] [--verbose] [--repeat N] [--only linear-2d|circle] [--json FILE]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "coadapt/mesh/resources.hpp"

using namespace coadapt;

namespace {

struct Case {
  const char* name;
  double h0, H;
};

// The docs/benchmarks.md metrics, in closed form (no trigonometry: the
// remesher's time, not the metric's, is what this measures; equal to
// from_sizes(h_r, H, atan2(dy, dx)) to round-off, checked at start-up).
Tensor2 linear2d(const Point2& p, double h0, double H) {
  const double h = h0 + 2 * (H - h0) * std::abs(p[1] - 0.5);
  return {1 / (H * H), 0.0, 1 / (h * h)};
}
Tensor2 circle(const Point2& p, double h0, double H) {
  const double dx = p[0] - 0.5, dy = p[1] - 0.5, r2 = dx * dx + dy * dy;
  const double hr = h0 + 2 * (H - h0) * std::abs(std::sqrt(r2) - 0.5), lt = 1 / (H * H);
  if (!(r2 > 0)) return {1 / (hr * hr), 0.0, lt};  // the centre: θ = atan2(0, 0) = 0
  // M = λ_t I + (λ_r − λ_t) n nᵀ, n = (dx, dy)/r.
  const double f = (1 / (hr * hr) - lt) / r2;
  return {lt + f * dx * dx, f * dx * dy, lt + f * dy * dy};
}
Tensor2 circle_reference(const Point2& p, double h0, double H) {
  const double dx = p[0] - 0.5, dy = p[1] - 0.5, r = std::hypot(dx, dy);
  return from_sizes(h0 + 2 * (H - h0) * std::abs(r - 0.5), H, std::atan2(dy, dx));
}
/// The closed forms against from_sizes on a grid; exits if they differ.
void check_closed_forms() {
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) {
      const Point2 p{i / 40.0, j / 40.0};
      const Tensor2 a = circle(p, 1e-3, 0.02), b = circle_reference(p, 1e-3, 0.02);
      const Tensor2 c = linear2d(p, 1e-3, 0.02),
                    d = from_sizes(0.02, 1e-3 + 2 * (0.02 - 1e-3) * std::abs(p[1] - 0.5), 0.0);
      const double scale = std::max(b.m11, b.m22) + std::max(d.m11, d.m22);
      const double err = std::abs(a.m11 - b.m11) + std::abs(a.m12 - b.m12) +
                         std::abs(a.m22 - b.m22) + std::abs(c.m11 - d.m11) +
                         std::abs(c.m12 - d.m12) + std::abs(c.m22 - d.m22);
      if (!(err <= 1e-12 * scale)) {
        std::fprintf(stderr, "bench_remesh: closed-form metric differs at (%g, %g) by %g\n", p[0],
                     p[1], err);
        std::exit(2);
      }
    }
}

/// Runs FreeFem++ on the case; returns false (and says why) when it cannot.
bool run_freefem(const Case& c, bool lin, double expected, const AnalyticMetric& field,
                 MetricMeshQuality& q, double& seconds) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("coadapt-bench-ff-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string edp = (dir / "case.edp").string(), mesh = (dir / "ff.mesh").string(),
                    log = (dir / "log").string();
  {
    std::ofstream e(edp);
    e << "real h0 = " << c.h0 << ", H = " << c.H
      << ";\nmesh Th = square(20, 20);\nfespace Vh(Th, P1);\n";
    if (lin)
      e << "func h = h0 + 2*(H-h0)*abs(y-0.5);\n";
    else
      e << "func hr = h0 + 2*(H-h0)*abs(sqrt((x-0.5)^2+(y-0.5)^2)-0.5);\nfunc th = atan2(y-0.5, "
           "x-0.5);\n";
    e << "real t = 0;\nfor (int k = 0; k < 4; k++) {\n";
    if (lin)
      e << "  Vh m11 = 1/H^2, m12 = 0, m22 = 1/h^2;\n";
    else
      e << "  Vh m11 = cos(th)^2/hr^2 + sin(th)^2/H^2, m12 = cos(th)*sin(th)*(1/hr^2 - 1/H^2), "
           "m22 = sin(th)^2/hr^2 + cos(th)^2/H^2;\n";
    e << "  real t0 = clock();\n  Th = adaptmesh(Th, m11, m12, m22, IsMetric=1, nbvx="
      << static_cast<long>(3 * expected + 100000)
      << ", ratio=0);\n  t += clock() - t0;\n}\ncout << \"coadapt-bench \" << t << "
         "endl;\nsavemesh(Th, \""
      << mesh << "\");\n";
  }
  const std::string cmd = "cd '" + dir.string() + "' && FreeFem++-nw -nw -v 0 case.edp > log 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream l(log);
  std::string word;
  seconds = -1;
  while (l >> word)
    if (word == "coadapt-bench") l >> seconds;
  bool ok = rc == 0 && seconds >= 0 && fs::exists(mesh);
  if (ok) {
    try {
      const Mesh m = read_mesh(mesh);
      q = measure(m, sample(field, m));
    } catch (const std::exception& e) {
      std::printf("  FreeFem's mesh could not be read: %s\n", e.what());
      ok = false;
    }
  } else {
    std::printf("  FreeFem++ failed (status %d); see %s\n", rc, log.c_str());
  }
  if (ok) fs::remove_all(dir);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  coadapt::tune_allocator();
  check_closed_forms();
  std::string sizes = "all", json, method = "lbfgs", only;
  int acvt = AcvtOptions{}.iterations;
  int smooth = RemeshOptions{}.smoothing_sweeps;
  bool verbose = false;
  int repeat = 1;
  bool freefem = std::system("command -v FreeFem++-nw > /dev/null 2>&1") == 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sizes" && i + 1 < argc)
      sizes = argv[++i];
    else if (a == "--acvt" && i + 1 < argc)
      acvt = std::stoi(argv[++i]);
    else if (a == "--smooth" && i + 1 < argc)
      smooth = std::stoi(argv[++i]);
    else if (a == "--method" && i + 1 < argc)
      method = argv[++i];
    else if (a == "--json" && i + 1 < argc)
      json = argv[++i];
    else if (a == "--no-freefem")
      freefem = false;
    else if (a == "--verbose")
      verbose = true;
    else if (a == "--repeat" && i + 1 < argc)
      repeat = std::max(1, std::stoi(argv[++i]));
    else if (a == "--only" && i + 1 < argc)
      only = argv[++i];
    else {
      std::fprintf(stderr,
                   "usage: bench_remesh [--sizes small|medium|all] [--acvt N] [--smooth N] "
                   "[--method lloyd|lbfgs] [--no-freefem] [--verbose] [--repeat N] [--only "
                   "linear-2d|circle] [--json FILE]\n");
      return 1;
    }
  }
  std::vector<Case> cases = {{"linear-2d", 1.5e-3, 0.025}, {"circle", 1.5e-3, 0.025}};
  if (sizes != "small") {
    cases.push_back({"linear-2d", 5e-4, 8e-3});
    cases.push_back({"circle", 5e-4, 8e-3});
  }
  if (sizes == "all") {
    cases.push_back({"linear-2d", 1e-4, 3e-3});
    cases.push_back({"circle", 1e-4, 3e-3});
  }
  std::string out = "[\n";
  std::map<std::string, std::vector<std::pair<double, double>>>
      scaling;  // metric -> (triangles, seconds)
  std::printf("%-10s %8s %7s | %9s %9s %6s | %6s %6s %6s | %6s %6s %5s %3s | %7s %7s %9s\n",
              "metric", "h0", "H", "vertices", "2C/sqrt3", "dev%", "unit", "l_min", "l_max",
              "q_mean", "q_min", "<0.3", "inv", "time_s", "acvt_s", "tri/s");
  for (const auto& c : cases) {
    if (!only.empty() && only != c.name) continue;
    const Mesh background = structured_rectangle(20, 20);
    const bool lin = std::strcmp(c.name, "linear-2d") == 0;
    AnalyticMetric field(
        [&](const Point2& p) { return lin ? linear2d(p, c.h0, c.H) : circle(p, c.h0, c.H); });
    RemeshOptions o;
    o.acvt.iterations = acvt;
    o.smoothing_sweeps = smooth;
    o.acvt.method = method == "lloyd" ? AcvtMethod::Lloyd : AcvtMethod::Lbfgs;
    if (verbose) o.progress = [](const std::string& s) { std::printf("  %s\n", s.c_str()); };
    RemeshReport r;
    Mesh m = remesh(background, field, o, &r);
    for (int k = 1; k < repeat; ++k) {  // best of `repeat` (same mesh: deterministic)
      RemeshReport again;
      m = remesh(background, field, o, &again);
      if (again.time_s < r.time_s) r = again;
    }
    const auto q = measure(m, sample(field, m));
    // The exact complexity of the analytic metric (fine quadrature on a fine grid).
    const Mesh fine = structured_rectangle(400, 400);
    const double C = complexity(fine, sample(field, fine));
    const double expected = expected_vertices(C);
    std::printf(
        "%-10s %8.1e %7.4f | %9d %9.0f %+6.1f | %6.4f %6.3f %6.3f | %6.4f %6.3f %5d %3d | %7.2f "
        "%7.2f %9.0f\n",
        c.name, c.h0, c.H, q.n_vertices, expected, 100 * (q.n_vertices / expected - 1),
        q.unit_edge_fraction, q.edge_length_min, q.edge_length_max, q.quality_mean, q.quality_min,
        q.quality_below_0_3, q.inverted, r.time_s, r.acvt_time_s, q.n_triangles / r.time_s);
    std::fflush(stdout);
    scaling[c.name].push_back({static_cast<double>(q.n_triangles), r.time_s});
    MetricMeshQuality fq;
    double fs_time = -1;
    if (freefem && run_freefem(c, lin, expected, field, fq, fs_time)) {
      std::printf(
          "%-10s %8.1e %7.4f | %9d %9.0f %+6.1f | %6.4f %6.3f %6.3f | %6.4f %6.3f %5d %3d | %7.2f "
          "%7s %9.0f"
          "   <- FreeFem++ adaptmesh; coadapt/FreeFem time %.2f\n",
          "  FreeFem", c.h0, c.H, fq.n_vertices, expected, 100 * (fq.n_vertices / expected - 1),
          fq.unit_edge_fraction, fq.edge_length_min, fq.edge_length_max, fq.quality_mean,
          fq.quality_min, fq.quality_below_0_3, fq.inverted, fs_time, "-", fq.n_triangles / fs_time,
          r.time_s / fs_time);
      std::fflush(stdout);
    }
    char buf[1024];
    std::snprintf(
        buf, sizeof buf,
        "  {\"metric\": \"%s\", \"h0\": %g, \"H\": %g, \"n_vertices\": %d, \"n_triangles\": %d, "
        "\"expected_vertices\": %.1f, \"unit_edge_fraction\": %.5f, \"edge_length_min\": %.4f, "
        "\"edge_length_mean\": %.4f, \"edge_length_max\": %.4f, \"quality_min\": %.4f, "
        "\"quality_mean\": %.5f, "
        "\"inverted\": %d, \"passes\": %d, \"time_s\": %.3f, \"acvt_time_s\": %.3f, "
        "\"triangles_per_s\": %.0f}",
        c.name, c.h0, c.H, q.n_vertices, q.n_triangles, expected, q.unit_edge_fraction,
        q.edge_length_min, q.edge_length_mean, q.edge_length_max, q.quality_min, q.quality_mean,
        q.inverted, r.passes, r.time_s, r.acvt_time_s, q.n_triangles / r.time_s);
    out += buf;
    out += &c == &cases.back() ? "\n" : ",\n";
  }
  out += "]\n";
  // Growth with size: the least-squares slope s of log(time) against
  // log(triangles) (s = 1: linear), and the throughput of the largest size
  // over the smallest's.
  for (const auto& [name, pts] : scaling) {
    if (pts.size() < 2) continue;
    double mx = 0, my = 0;
    for (const auto& [n, t] : pts) mx += std::log(n), my += std::log(t);
    mx /= pts.size(), my /= pts.size();
    double sxy = 0, sxx = 0;
    for (const auto& [n, t] : pts)
      sxy += (std::log(n) - mx) * (std::log(t) - my), sxx += std::pow(std::log(n) - mx, 2);
    const auto& a = pts.front();
    const auto& b = pts.back();
    std::printf(
        "%s: time ~ triangles^%.3f over %.0f .. %.0f triangles; throughput largest / smallest "
        "%.2f\n",
        name.c_str(), sxy / sxx, a.first, b.first, (b.first / b.second) / (a.first / a.second));
  }
  if (!json.empty()) std::ofstream(json) << out;
  return 0;
}
