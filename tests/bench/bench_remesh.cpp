// Remesher benchmark: the analytic metrics of BENCHMARKS.md (linear-2d,
// circle) at several sizes, from a coarse structured background mesh, one
// thread. Prints the BENCHMARKS.md measures and throughput per run.
//
//   bench_remesh [--sizes small|all] [--acvt N] [--method lloyd|lbfgs] [--json FILE]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/remesh.hpp"

using namespace coadapt;

namespace {

struct Case {
  const char* name;
  double h0, H;
};

Tensor2 linear2d(const Point2& p, double h0, double H) {
  return from_sizes(H, h0 + 2 * (H - h0) * std::abs(p[1] - 0.5), 0.0);
}
Tensor2 circle(const Point2& p, double h0, double H) {
  const double dx = p[0] - 0.5, dy = p[1] - 0.5, r = std::hypot(dx, dy);
  return from_sizes(h0 + 2 * (H - h0) * std::abs(r - 0.5), H, std::atan2(dy, dx));
}

}  // namespace

int main(int argc, char** argv) {
  std::string sizes = "all", json, method = "lbfgs";
  int acvt = 10;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sizes" && i + 1 < argc) sizes = argv[++i];
    else if (a == "--acvt" && i + 1 < argc) acvt = std::stoi(argv[++i]);
    else if (a == "--method" && i + 1 < argc) method = argv[++i];
    else if (a == "--json" && i + 1 < argc) json = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_remesh [--sizes small|medium|all] [--acvt N] [--method lloyd|lbfgs] [--json FILE]\n");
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
  std::printf("%-10s %8s %7s | %9s %9s %6s | %6s %6s %6s | %6s %6s %5s %3s | %7s %7s %9s\n", "metric", "h0", "H",
              "vertices", "2C/sqrt3", "dev%", "unit", "l_min", "l_max", "q_mean", "q_min", "<0.3", "inv", "time_s",
              "acvt_s", "tri/s");
  for (const auto& c : cases) {
    const Mesh background = structured_rectangle(20, 20);
    const bool lin = std::strcmp(c.name, "linear-2d") == 0;
    AnalyticMetric field([&](const Point2& p) { return lin ? linear2d(p, c.h0, c.H) : circle(p, c.h0, c.H); });
    RemeshOptions o;
    o.acvt.iterations = acvt;
    o.acvt.method = method == "lloyd" ? AcvtMethod::Lloyd : AcvtMethod::Lbfgs;
    RemeshReport r;
    const Mesh m = remesh(background, field, o, &r);
    const auto q = measure(m, sample(field, m));
    // The exact complexity of the analytic metric (fine quadrature on a fine grid).
    const Mesh fine = structured_rectangle(400, 400);
    const double C = complexity(fine, sample(field, fine));
    const double expected = expected_vertices(C);
    std::printf("%-10s %8.1e %7.4f | %9d %9.0f %+6.1f | %6.4f %6.3f %6.3f | %6.4f %6.3f %5d %3d | %7.2f %7.2f %9.0f\n",
                c.name, c.h0, c.H, q.n_vertices, expected, 100 * (q.n_vertices / expected - 1), q.unit_edge_fraction,
                q.edge_length_min, q.edge_length_max, q.quality_mean, q.quality_min, q.quality_below_0_3, q.inverted,
                r.time_s, r.acvt_time_s, q.n_triangles / r.time_s);
    std::fflush(stdout);
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "  {\"metric\": \"%s\", \"h0\": %g, \"H\": %g, \"n_vertices\": %d, \"n_triangles\": %d, "
                  "\"expected_vertices\": %.1f, \"unit_edge_fraction\": %.5f, \"edge_length_min\": %.4f, "
                  "\"edge_length_mean\": %.4f, \"edge_length_max\": %.4f, \"quality_min\": %.4f, \"quality_mean\": %.5f, "
                  "\"inverted\": %d, \"passes\": %d, \"time_s\": %.3f, \"acvt_time_s\": %.3f, \"triangles_per_s\": %.0f}",
                  c.name, c.h0, c.H, q.n_vertices, q.n_triangles, expected, q.unit_edge_fraction, q.edge_length_min,
                  q.edge_length_mean, q.edge_length_max, q.quality_min, q.quality_mean, q.inverted, r.passes, r.time_s,
                  r.acvt_time_s, q.n_triangles / r.time_s);
    out += buf;
    out += &c == &cases.back() ? "\n" : ",\n";
  }
  out += "]\n";
  if (!json.empty()) std::ofstream(json) << out;
  return 0;
}
