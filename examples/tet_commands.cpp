// `coadapt tetmesh` and the 3D half of `coadapt quality`.
#include "tet_commands.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/expression.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/remesh3.hpp"
#include "coadapt/mesh/tetmesh.hpp"

namespace coadapt {

namespace {

std::vector<double> numbers(const std::string& text, std::size_t n, const char* what) {
  std::vector<double> out;
  for (const auto& part : detail::split(text, ',')) {
    char* end = nullptr;
    const double v = std::strtod(part.c_str(), &end);
    COADAPT_CHECK(!part.empty() && end && *end == '\0' && std::isfinite(v), what, ": '", text,
                  "' is not ", n, " numbers separated by commas");
    out.push_back(v);
  }
  COADAPT_CHECK(out.size() == n, what, ": '", text, "' is not ", n, " numbers separated by commas");
  return out;
}

nlohmann::json quality_json(const TetQuality& q) {
  return {
      {"n_tetrahedra", q.n_tetrahedra},           {"dihedral_min_deg", q.dihedral_min},
      {"dihedral_max_deg", q.dihedral_max},       {"radius_ratio_min", q.radius_ratio_min},
      {"radius_ratio_mean", q.radius_ratio_mean}, {"mean_ratio_min", q.mean_ratio_min},
      {"mean_ratio_mean", q.mean_ratio_mean},     {"tetrahedra_below_10_deg", q.below_10_degrees}};
}

void write_json_file(const nlohmann::json& j, const std::string& path) {
  if (path.empty()) return;
  const std::string text = j.dump(2) + "\n";
  write_file_atomically(path, [&](std::ostream& o) { o << text; });
}

}  // namespace

MetricFunction3 tensor_expression3(const std::string& text) {
  auto e = std::make_shared<ExpressionList>(text, 6, "--metric-expr", "", 3);
  return [e](const Point3& p) {
    const auto v = e->at(p);
    const Tensor3 t{v[0], v[1], v[2], v[3], v[4], v[5]};
    COADAPT_CHECK(is_spd(t), "--metric-expr at (", p[0], ", ", p[1], ", ", p[2], "): (", v[0], ", ",
                  v[1], ", ", v[2], ", ", v[3], ", ", v[4], ", ", v[5],
                  ") is not symmetric positive definite");
    return t;
  };
}

MetricFunction3 size_expression3(const std::string& text) {
  auto e = std::make_shared<ExpressionList>(text, 1, "--size-expr", "", 3);
  return [e](const Point3& p) {
    const double h = e->at(p)[0];
    COADAPT_CHECK(h > 0, "--size-expr at (", p[0], ", ", p[1], ", ", p[2], "): h = ", h,
                  " must be > 0");
    return isotropic3(h);
  };
}

int run_tetmesh(const TetMeshArgs& a) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto ext = std::filesystem::path(a.out).extension().string();
  COADAPT_CHECK(ext == ".mesh" || ext == ".msh" || ext == ".vtu", a.out,
                ": unknown output format '", ext, "' (.mesh, .msh or .vtu)");
  TetMeshOptions o;
  o.recovery = a.recovery == "constrained" ? Recovery::Constrained : Recovery::Conforming;
  o.cvdt_iterations = a.optimize == "none" ? 0 : a.cvdt_iterations;
  o.cvdt_mean_ratio = a.cvdt_mean_ratio;
  std::shared_ptr<ExpressionList> size;
  if (!a.size_expr.empty()) {
    size = std::make_shared<ExpressionList>(a.size_expr, 1, "--size-expr", "", 3);
    o.size = [size](const Point3& p) {
      const double h = size->at(p)[0];
      COADAPT_CHECK(h > 0, "--size-expr: the size ", h, " at (", p[0], ", ", p[1], ", ", p[2],
                    ") must be positive");
      return h;
    };
  }
  for (const auto& h : a.holes) {
    const auto v = numbers(h, 3, "--hole");
    o.holes.push_back({v[0], v[1], v[2]});
  }
  for (const auto& r : a.regions) {
    const auto v = numbers(r, 4, "--region");
    COADAPT_CHECK(v[3] == std::floor(v[3]) && v[3] > 0 && v[3] < 2147483647.0, "--region: '", r,
                  "': the reference must be a positive integer");
    o.region_seeds.push_back({{v[0], v[1], v[2]}, static_cast<int>(v[3])});
  }
  const auto t_read = Clock::now();
  const Surface s = read_surface(a.surface);
  const double read_s = std::chrono::duration<double>(Clock::now() - t_read).count();
  if (!a.quiet)
    o.progress = [&](const std::string& phase) {
      std::fprintf(stderr, "\r  tetmesh: %-10s done at %6.2f s", phase.c_str(),
                   std::chrono::duration<double>(Clock::now() - start).count());
    };
  TetMeshReport r;
  const VolumeMesh m = tetmesh(s, o, &r);
  if (!a.quiet) std::fprintf(stderr, "\n");
  const auto t_write = Clock::now();
  write_volume_mesh(m, a.out);
  std::vector<std::string> outputs{a.out};
  if (a.vtu && ext != ".vtu") {
    const std::string vtu = (std::filesystem::path(a.out).replace_extension(".vtu")).string();
    write_vtu(m, vtu);
    outputs.push_back(vtu);
  }
  const double write_s = std::chrono::duration<double>(Clock::now() - t_write).count();

  nlohmann::json j;
  j["input"] = {{"surface", a.surface},
                {"vertices", r.input_vertices},
                {"triangles", r.input_triangles},
                {"facets", r.facets}};
  j["recovery"] = a.recovery;
  j["steiner_points"] = {{"surface", r.steiner_surface}, {"interior", r.steiner_interior}};
  if (r.steiner_conforming > 0) j["steiner_points"]["moved_off_surface"] = r.steiner_conforming;
  j["vertices"] = r.vertices;
  j["tetrahedra"] = r.tetrahedra;
  j["boundary_triangles"] = r.boundary_triangles;
  j["regions"] = r.regions;
  j["quality"] = quality_json(r.quality);
  j["edges_within_size"] = r.size_share;
  j["cvdt"] = {{"iterations", r.cvdt_iterations},
               {"energy", r.cvdt_energy},
               {"mean_ratio_mean", r.cvdt_mean_ratio}};
  j["slivers"] = {{"flips", r.flips}, {"moves", r.moves}};
  nlohmann::json times = {{"read", read_s}};
  for (const auto& [name, sec] : r.times) times[name] = sec;
  times["write"] = write_s;
  times["total"] = std::chrono::duration<double>(Clock::now() - start).count();
  j["times"] = times;
  j["outputs"] = outputs;
  write_json_file(j, a.json);
  if (!a.quiet)
    std::printf(
        "wrote %s: %d vertices, %d tetrahedra (%d regions), %d boundary triangles; Steiner "
        "points after recovery %d on the surface, %d inside; dihedral %.1f..%.1f deg, mean ratio "
        "min %.3f mean %.3f; %.0f tetrahedra/s\n",
        a.out.c_str(), r.vertices, r.tetrahedra, r.regions, r.boundary_triangles, r.steiner_surface,
        r.steiner_interior, r.quality.dihedral_min, r.quality.dihedral_max,
        r.quality.mean_ratio_min, r.quality.mean_ratio_mean,
        r.tetrahedra / times["total"].get<double>());
  return 0;
}

namespace {

/// The 3D metric of the command line: six expressions (a tensor) or one (an
/// isotropic size). A 2D metric (three expressions) or a .sol file is refused
/// with what to give instead.
MetricFunction3 metric_of(const std::string& metric_expr, const std::string& size_expr,
                          const std::string& sol, const std::string& mesh,
                          const VolumeMesh& background) {
  COADAPT_CHECK(metric_expr.empty() + size_expr.empty() + sol.empty() == 2,
                "a 3D mesh needs exactly one of --metric, --metric-expr and --size-expr");
  if (!sol.empty()) {
    const VertexField f = read_medit_sol(sol);
    COADAPT_CHECK(f.type == 1 || f.dimension == 3, sol, ": a 2D tensor field for the 3D mesh ",
                  mesh, " (a 3D .sol has Dimension 3 and six entries per tensor)");
    COADAPT_CHECK(f.n_vertices() == background.n_vertices(), sol, ": ", f.n_vertices(),
                  " values for the ", background.n_vertices(), " vertices of ", mesh);
    Metric3 m;
    m.tensors.reserve(f.n_vertices());
    for (int v = 0; v < f.n_vertices(); ++v) {
      if (f.type == 1) {
        const double h = f.values[v];
        COADAPT_CHECK(std::isfinite(h) && h > 0, sol, ": vertex ", v + 1, ": size ", h,
                      " must be positive");
        m.tensors.push_back(isotropic3(h));
      } else {
        const double* x = &f.values[6 * v];
        m.tensors.push_back({x[0], x[1], x[2], x[3], x[4], x[5]});
      }
    }
    auto field = std::make_shared<BackgroundMetric3>(background, m, sol);
    return [field](const Point3& p) { return (*field)(p); };
  }
  if (!metric_expr.empty()) {
    const std::size_t n = detail::split(metric_expr, ';').size();
    COADAPT_CHECK(n == 6, "--metric-expr '", metric_expr, "': ", mesh,
                  " is 3D and needs six "
                  "expressions m11; m12; m13; m22; m23; m33 of x, y, z (found ",
                  n, n == 3 ? ": a 2D metric)" : ")");
    return tensor_expression3(metric_expr);
  }
  const std::size_t n = detail::split(size_expr, ';').size();
  COADAPT_CHECK(n == 1, "--size-expr '", size_expr, "': ", mesh,
                " is 3D and needs one expression h(x, y, z) (found ", n, ")");
  return size_expression3(size_expr);
}

nlohmann::json metric_json(const MetricQuality3& q) {
  return {{"n_vertices", q.vertices},
          {"n_tetrahedra", q.tetrahedra},
          {"n_edges", q.edges},
          {"unit_edge_fraction", q.unit_edge_fraction},
          {"edge_length_min", q.length_min},
          {"edge_length_mean", q.length_mean},
          {"edge_length_max", q.length_max},
          {"quality_min", q.quality_min},
          {"quality_mean", q.quality_mean},
          {"quality_below_0_1", q.quality_below_0_1},
          {"below_10_degrees_share", q.below_10_degrees_share},
          {"complexity", q.complexity},
          {"expected_vertices", q.expected_vertices}};
}

}  // namespace

int run_quality_3d(const std::string& mesh, const std::string& json, const std::string& metric_expr,
                   const std::string& size_expr, const std::string& sol) {
  const auto start = std::chrono::steady_clock::now();
  const VolumeMesh m = read_volume_mesh(mesh);
  COADAPT_CHECK(m.n_tetrahedra() > 0, mesh, ": no tetrahedra to measure");
  nlohmann::json j = quality_json(tet_quality(m));
  j["n_vertices"] = m.n_vertices();
  if (!metric_expr.empty() || !size_expr.empty() || !sol.empty())
    j["metric"] =
        metric_json(measure_metric_quality3(m, metric_of(metric_expr, size_expr, sol, mesh, m)));
  j["time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << j.dump(2) << '\n';
  write_json_file(j, json);
  return 0;
}

int run_remesh_3d(const Remesh3Args& a) {
  const auto start = std::chrono::steady_clock::now();
  const VolumeMesh in = read_volume_mesh(a.mesh);
  COADAPT_CHECK(in.n_tetrahedra() > 0, a.mesh, ": no tetrahedra to remesh");
  const MetricFunction3 metric = metric_of(a.metric_expr, a.size_expr, a.sol, a.mesh, in);
  Remesh3Options o;
  if (!a.quiet && ::isatty(2))
    o.progress = [](const std::string& s) {
      std::fprintf(stderr, "\r\033[K%s", s.c_str()), std::fflush(stderr);
    };
  // Exactly N once a remesh ends within the remesher's tolerance of it.
  if (a.vertices > 0) o.exact_vertices = static_cast<int>(std::lround(a.vertices));
  Remesh3Report r;
  VolumeMesh out;
  double scale = 1;
  int corrections = 0;
  if (a.vertices > 0) {
    // The complexity on the input's vertices, then up to two corrections by
    // the count a remesh delivered (a coarse input under-samples a sharp
    // metric's complexity).
    Metric3 on_input;
    for (const auto& p : in.points) on_input.tensors.push_back(metric(p));
    scale = std::pow(a.vertices / expected_vertices3(complexity(in, on_input)), 2.0 / 3.0);
  }
  for (;;) {
    const MetricFunction3 scaled = [&](const Point3& p) { return scale * metric(p); };
    out = remesh3(in, scaled, o, &r);
    if (a.vertices <= 0 || corrections == 2) break;
    const double ratio = out.n_vertices() / a.vertices;
    if (std::abs(ratio - 1) <= 0.05) break;
    scale *= std::pow(1 / ratio, 2.0 / 3.0);
    ++corrections;
  }
  if (o.progress) std::fprintf(stderr, "\r\033[K");
  write_volume_mesh(out, a.out);
  if (a.vtu) write_vtu(out, std::filesystem::path(a.out).replace_extension(".vtu").string());
  nlohmann::json j = metric_json(r.quality);
  j["euclidean"] = quality_json(tet_quality(out));
  j["passes"] = r.passes;
  j["splits"] = r.splits;
  j["collapses"] = r.collapses;
  j["swaps"] = r.swaps;
  j["moves"] = r.moves;
  j["remesh_s"] = r.seconds;
  if (a.vertices > 0) {
    j["metric_scale"] = scale;
    j["count_corrections"] = corrections;
    j["count_adjustment"] = r.count_adjustment;
  }
  j["input"] = {{"n_vertices", in.n_vertices()}, {"n_tetrahedra", in.n_tetrahedra()}};
  j["time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << j.dump(2) << '\n';
  write_json_file(j, a.json);
  return 0;
}

}  // namespace coadapt
