// ACVT benchmark: Lloyd against L-BFGS on the same energy, from the same unit
// mesh (the remesher without its ACVT phase), energy per iteration; and the
// time of one CGAL lloyd_optimize_mesh_2 iteration on an isotropic mesh of
// the same size (the number measured for CGAL at 6.3 s per 100k).
//
//   bench_acvt [--h0 5e-4] [--H 8e-3] [--lloyd 50] [--lbfgs 50] [--reconnect-every K] [--cgal]
//   [--json FILE]
#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_mesh_face_base_2.h>
#include <CGAL/Delaunay_mesh_size_criteria_2.h>
#include <CGAL/Delaunay_mesh_vertex_base_2.h>
#include <CGAL/Delaunay_mesher_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/lloyd_optimize_mesh_2.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "coadapt/mesh/resources.hpp"

using namespace coadapt;
using Clock = std::chrono::steady_clock;

static double cgal_lloyd_iteration_seconds(int target_vertices, int& n_vertices) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Vb = CGAL::Delaunay_mesh_vertex_base_2<K>;
  using Fb = CGAL::Delaunay_mesh_face_base_2<K>;
  using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
  using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds>;
  using Criteria = CGAL::Delaunay_mesh_size_criteria_2<CDT>;
  CDT cdt;
  auto a = cdt.insert({0, 0}), b = cdt.insert({1, 0}), c = cdt.insert({1, 1}),
       d = cdt.insert({0, 1});
  cdt.insert_constraint(a, b);
  cdt.insert_constraint(b, c);
  cdt.insert_constraint(c, d);
  cdt.insert_constraint(d, a);
  const double h = std::sqrt(2.0 / (std::sqrt(3.0) * target_vertices));
  CGAL::refine_Delaunay_mesh_2(cdt, Criteria(0.125, 1.3 * h));
  n_vertices = static_cast<int>(cdt.number_of_vertices());
  const auto t = Clock::now();
  CGAL::lloyd_optimize_mesh_2(cdt, CGAL::parameters::max_iteration_number = 1);
  return std::chrono::duration<double>(Clock::now() - t).count();
}

int main(int argc, char** argv) {
  coadapt::tune_allocator();
  double h0 = 5e-4, H = 8e-3;
  int n_lloyd = 50, n_lbfgs = 50, reconnect_every = AcvtOptions{}.lbfgs_reconnect_every;
  bool cgal = false;
  std::string json;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--h0" && i + 1 < argc)
      h0 = std::stod(argv[++i]);
    else if (a == "--H" && i + 1 < argc)
      H = std::stod(argv[++i]);
    else if (a == "--lloyd" && i + 1 < argc)
      n_lloyd = std::stoi(argv[++i]);
    else if (a == "--lbfgs" && i + 1 < argc)
      n_lbfgs = std::stoi(argv[++i]);
    else if (a == "--reconnect-every" && i + 1 < argc)
      reconnect_every = std::stoi(argv[++i]);
    else if (a == "--cgal")
      cgal = true;
    else if (a == "--json" && i + 1 < argc)
      json = argv[++i];
    else {
      std::fprintf(stderr,
                   "usage: bench_acvt [--h0 H0] [--H H] [--lloyd N] [--lbfgs N] [--reconnect-every "
                   "K] [--cgal] [--json FILE]\n");
      return 1;
    }
  }
  AnalyticMetric field([&](const Point2& p) {
    return from_sizes(H, h0 + 2 * (H - h0) * std::abs(p[1] - 0.5), 0.0);
  });
  RemeshOptions o;
  o.acvt.iterations = 0;
  const Mesh unit = remesh(structured_rectangle(20, 20), field, o);
  std::printf("ACVT on linear-2d(%g, %g): %d vertices, %d triangles (unit mesh without ACVT)\n", h0,
              H, unit.n_vertices(), unit.n_triangles());
  AcvtReport runs[2];
  for (int k = 0; k < 2; ++k) {
    Mesh m = unit;
    AcvtOptions a;
    a.method = k == 0 ? AcvtMethod::Lloyd : AcvtMethod::Lbfgs;
    a.iterations = k == 0 ? n_lloyd : n_lbfgs;
    a.lbfgs_reconnect_every = reconnect_every;
    runs[k] = optimize_acvt(m, field, a);
    const auto q = measure(m, sample(field, m));
    std::printf(
        "  %-6s %3zu iterations %7.3f s (%.4f s/iteration, %.2f us per vertex-iteration): energy "
        "%.6e -> %.6e; "
        "unit %.4f, q_mean %.4f, q_min %.3f\n",
        k == 0 ? "Lloyd" : "L-BFGS", runs[k].energy.size() - 1, runs[k].seconds.back(),
        runs[k].seconds.back() / std::max<std::size_t>(1, runs[k].energy.size() - 1),
        1e6 * runs[k].seconds.back() / std::max<std::size_t>(1, runs[k].energy.size() - 1) /
            unit.n_vertices(),
        runs[k].energy.front(), runs[k].energy.back(), q.unit_edge_fraction, q.quality_mean,
        q.quality_min);
  }
  const double target = runs[0].energy.back();
  int reach = -1;
  for (std::size_t i = 0; i < runs[1].energy.size(); ++i)
    if (runs[1].energy[i] <= target) {
      reach = static_cast<int>(i);
      break;
    }
  if (reach >= 0)
    std::printf(
        "  L-BFGS reaches Lloyd's %d-iteration energy after %d iterations, %.3f s (Lloyd: %.3f "
        "s)\n",
        n_lloyd, reach, runs[1].seconds[reach], runs[0].seconds.back());
  else
    std::printf("  L-BFGS did not reach Lloyd's %d-iteration energy in %d iterations\n", n_lloyd,
                n_lbfgs);
  std::printf("  energy per iteration (Lloyd | L-BFGS):\n");
  for (std::size_t i = 0; i < std::max(runs[0].energy.size(), runs[1].energy.size()); ++i) {
    std::printf("   %3zu ", i);
    for (int k = 0; k < 2; ++k)
      i < runs[k].energy.size() ? std::printf(" %.8e", runs[k].energy[i])
                                : std::printf(" %14s", "");
    std::printf("\n");
  }
  double cgal_s = -1;
  int cgal_n = 0;
  if (cgal) {
    cgal_s = cgal_lloyd_iteration_seconds(unit.n_vertices(), cgal_n);
    const double ours =
        runs[0].seconds.back() / std::max<std::size_t>(1, runs[0].energy.size() - 1);
    std::printf(
        "  CGAL lloyd_optimize_mesh_2, isotropic, %d vertices: %.3f s for one iteration; coadapt "
        "Lloyd %.4f s "
        "per iteration: %.0fx faster\n",
        cgal_n, cgal_s, ours, cgal_s / ours);
  }
  if (!json.empty()) {
    std::ofstream out(json);
    out << "{\"n_vertices\": " << unit.n_vertices() << ", \"lloyd_s\": " << runs[0].seconds.back()
        << ", \"lbfgs_s\": " << runs[1].seconds.back() << ", \"lbfgs_reach_iteration\": " << reach
        << ", \"cgal_lloyd_iteration_s\": " << cgal_s << "}\n";
  }
  return 0;
}
