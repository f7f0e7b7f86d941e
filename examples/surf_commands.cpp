// `coadapt surfmesh`: the geometry and the metric of the command line, the
// ACVT surface mesher, and its report.
#include "surf_commands.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/expression.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/surfmesh.hpp"
#include "tet_commands.hpp"

namespace coadapt {

namespace {

std::array<double, 6> parse_box(const std::string& text) {
  const auto parts = detail::split(text, ',');
  COADAPT_CHECK(parts.size() == 6, "--box '", text, "': expected x0,x1,y0,y1,z0,z1");
  std::array<double, 6> b{};
  for (int i = 0; i < 6; ++i) {
    char* end = nullptr;
    b[i] = std::strtod(parts[i].c_str(), &end);
    COADAPT_CHECK(!parts[i].empty() && *end == '\0' && std::isfinite(b[i]), "--box '", text, "': '",
                  parts[i], "' is not a number");
  }
  return b;
}

std::unique_ptr<SurfaceGeometry> geometry_of(const SurfMeshArgs& a) {
  COADAPT_CHECK(a.input.empty() + a.implicit.empty() + a.shape.empty() == 2,
                "surfmesh needs exactly one of INPUT, --implicit and --shape");
  if (!a.shape.empty()) return shape_geometry(a.shape);
  if (!a.implicit.empty()) {
    COADAPT_CHECK(!a.box.empty(), "--implicit needs --box x0,x1,y0,y1,z0,z1");
    auto e = std::make_shared<ExpressionList>(a.implicit, 1, "--implicit", "", 3);
    return implicit_geometry([e](const Point3& p) { return e->at(p)[0]; }, parse_box(a.box),
                             "--implicit '" + a.implicit + "'");
  }
  return triangulated_geometry(read_surface(a.input), a.input, a.ridge_angle);
}

MetricFunction3 metric_of(const SurfMeshArgs& a, const SurfaceGeometry& g) {
  COADAPT_CHECK(a.size_expr.empty() + a.metric_expr.empty() + (a.chordal <= 0) == 2,
                "surfmesh needs exactly one of --size-expr, --metric-expr and --chordal");
  if (!a.size_expr.empty()) return size_expression3(a.size_expr);
  if (!a.metric_expr.empty()) return tensor_expression3(a.metric_expr);
  const auto b = g.box();
  const double diagonal = std::hypot(b[1] - b[0], b[3] - b[2], b[5] - b[4]);
  const double h_max = a.h_max > 0 ? a.h_max : diagonal / 10;
  const double h_min = a.h_min > 0 ? a.h_min : diagonal / 1e4;
  COADAPT_CHECK(h_min < h_max, "--hmin ", h_min, " must be below --hmax ", h_max);
  const double eps = a.chordal, aniso = a.max_anisotropy;
  return [&g, eps, h_min, h_max, aniso](const Point3& p) {
    Point3 n;
    const auto k = g.curvature(p, &n);
    return chordal_metric(k, n, eps, h_min, h_max, aniso);
  };
}

}  // namespace

int run_surfmesh(const SurfMeshArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  const auto ext = std::filesystem::path(a.out).extension().string();
  COADAPT_CHECK(ext == ".mesh" || ext == ".stl" || ext == ".off", a.out,
                ": unknown output format '", ext, "' (.mesh, .stl or .off)");
  const auto geometry = geometry_of(a);
  const double geometry_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const MetricFunction3 metric = metric_of(a, *geometry);
  SurfMeshOptions o;
  o.method = a.method == "lloyd" ? SurfMeshOptions::Method::Lloyd : SurfMeshOptions::Method::Lbfgs;
  o.acvt_iterations = a.iterations;
  o.vertices = a.vertices;
  o.measure = !a.quiet || !a.json.empty();
  if (!a.quiet && ::isatty(2))
    o.progress = [](const std::string& s) {
      std::fprintf(stderr, "\r\033[K%s", s.c_str()), std::fflush(stderr);
    };
  SurfMeshReport r;
  const Surface out = surfmesh(*geometry, metric, o, &r);
  if (o.progress) std::fprintf(stderr, "\r\033[K");
  write_surface(out, a.out);
  if (a.vtu) {
    VolumeMesh v;
    v.points = out.points;
    v.vertex_refs.assign(out.points.size(), 0);
    v.triangles = out.triangles;
    v.triangle_markers = out.refs;
    write_vtu(v, std::filesystem::path(a.out).replace_extension(".vtu").string());
  }
  const auto& q = r.quality;
  nlohmann::json j = {
      {"geometry", geometry->name()},
      {"n_vertices", q.vertices},
      {"n_triangles", q.triangles},
      {"n_edges", q.edges},
      {"genus", q.genus},
      {"components", q.components},
      {"boundary_loops", q.boundary_loops},
      {"closed", q.closed},
      {"manifold", q.manifold},
      {"oriented", q.oriented},
      {"unit_edge_fraction", q.unit_edge_share},
      {"edge_length_min", q.length_min},
      {"edge_length_mean", q.length_mean},
      {"edge_length_max", q.length_max},
      {"quality_min", q.quality_min},
      {"quality_mean", q.quality_mean},
      {"angle_min_deg", q.angle_min_deg},
      {"hausdorff_relative", q.hausdorff},
      {"complexity", q.complexity},
      {"expected_vertices", q.expected_vertices},
      {"metric_scale", r.metric_scale},
      {"initial_vertices", r.initial_vertices},
      {"reference_triangles", r.reference_triangles},
      {"splits", r.splits},
      {"collapses", r.collapses},
      {"flips", r.flips},
      {"moves", r.moves},
      {"rejected_moves", r.rejected_moves},
      {"acvt_energy", r.energy},
  };
  j["times_s"]["geometry"] = geometry_s;  // reading and checking the input, its search trees
  for (const auto& [name, s] : r.times) j["times_s"][name] = s;
  j["time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string text = j.dump(2) + "\n";
  if (!a.json.empty()) write_file_atomically(a.json, [&](std::ostream& s) { s << text; });
  if (!a.quiet) std::cout << text;
  return 0;
}

}  // namespace coadapt
