// The mesh commands: `mesh` (a problem's initial mesh), `remesh` and
// `quality` (a mesh and a metric from the command line: a medit .sol file on
// the mesh, or expressions of x and y), `convert`, and the parameter listing.
#include "mesh_commands.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/expression.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/mesh_svg.hpp"
#include "coadapt/mesh/quality.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "coadapt/mesh/resources.hpp"
#include "coadapt/mesh/tetmesh.hpp"
#include "coadapt/solver/parameters.hpp"
#include "tet_commands.hpp"

namespace coadapt {

namespace {

/// Multiplies another field by a constant (the metric scaled to a target count).
class ScaledField : public MetricField {
 public:
  ScaledField(std::shared_ptr<const MetricField> base, double alpha)
      : base_(std::move(base)), alpha_(alpha) {}
  Tensor2 at(const Point2& p, int& hint) const override { return alpha_ * base_->at(p, hint); }

 private:
  std::shared_ptr<const MetricField> base_;
  double alpha_;
};

/// An analytic field from expressions, with the expressions kept alive.
class ExpressionField : public MetricField {
 public:
  ExpressionField(const std::string& text, bool sizes)
      : e_(text, 3, sizes ? "--size-expr" : "--metric-expr"), sizes_(sizes) {}
  Tensor2 at(const Point2& p, int&) const override {
    const auto v = e_(p);
    Tensor2 t;
    if (sizes_) {
      COADAPT_CHECK(v[0] > 0 && v[1] > 0, "--size-expr: sizes (", v[0], ", ", v[1], ") at (", p[0],
                    ", ", p[1], ") must be positive");
      t = from_sizes(v[0], v[1], v[2]);
    } else {
      t = {v[0], v[1], v[2]};
    }
    COADAPT_CHECK(is_spd(t), sizes_ ? "--size-expr" : "--metric-expr", ": tensor (", t.m11, ", ",
                  t.m12, ", ", t.m22, ") at (", p[0], ", ", p[1],
                  ") is not symmetric positive definite");
    return t;
  }

 private:
  ExpressionList e_;
  bool sizes_;
};

std::string stem_of(const std::string& out) {
  std::filesystem::path p(out);
  return (p.parent_path() / p.stem()).string();
}

nlohmann::json quality_json(const MetricMeshQuality& q) {
  return {{"n_vertices", q.n_vertices},
          {"n_triangles", q.n_triangles},
          {"complexity", q.complexity},
          {"expected_vertices", q.expected_vertices},
          {"unit_edge_fraction", q.unit_edge_fraction},
          {"edge_length_min", q.edge_length_min},
          {"edge_length_mean", q.edge_length_mean},
          {"edge_length_max", q.edge_length_max},
          {"quality_min", q.quality_min},
          {"quality_mean", q.quality_mean},
          {"quality_below_0_3", q.quality_below_0_3},
          {"n_edges", q.n_edges},
          {"edges_far", q.edges_far},
          {"inverted", q.inverted},
          {"alignment_max", q.alignment_max},
          {"alignment_l2", q.alignment_l2},
          {"equidistribution_max", q.equidistribution_max},
          {"equidistribution_l2", q.equidistribution_l2}};
}

void write_json(const nlohmann::json& j, const std::string& path) {
  const std::string text = j.dump(2) + "\n";
  std::cout << text;
  if (!path.empty()) write_file_atomically(path, [&](std::ostream& o) { o << text; });
}

}  // namespace

std::shared_ptr<const MetricField> make_metric(const MetricArgs& a, const Mesh& mesh,
                                               Metric* on_mesh) {
  const int given = !a.sol.empty() + !a.metric_expr.empty() + !a.size_expr.empty();
  COADAPT_CHECK(given == 1, "give exactly one of --metric FILE.sol, --metric-expr, --size-expr (",
                given, " given)");
  if (!a.metric_expr.empty()) return std::make_shared<ExpressionField>(a.metric_expr, false);
  if (!a.size_expr.empty()) return std::make_shared<ExpressionField>(a.size_expr, true);
  const VertexField f = read_medit_sol(a.sol);
  COADAPT_CHECK(f.dimension == 2, a.sol, ": a 3D metric (Dimension ", f.dimension,
                ") for a 2D mesh");
  COADAPT_CHECK(f.n_vertices() == mesh.n_vertices(), a.sol, ": ", f.n_vertices(),
                " values for a mesh of ", mesh.n_vertices(), " vertices");
  Metric m;
  if (f.type == 1) {
    try {
      m = metric_from_sizes(f.values);
    } catch (const InputError& e) {
      throw InputError(a.sol + ": " + e.what());
    }
  } else {
    m.tensors.resize(f.n_vertices());
    for (int v = 0; v < f.n_vertices(); ++v)
      m.tensors[v] = {f.values[3 * v], f.values[3 * v + 1], f.values[3 * v + 2]};
  }
  m.validate(a.sol);
  auto field = std::make_shared<BackgroundMetric>(mesh, m);
  if (on_mesh) *on_mesh = std::move(m);
  return field;
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// The metric a remesh works with: the field it samples, and its discrete
/// form on the input (refined until it resolves the field), on which the
/// scaling, bounds and gradation act.
struct RemeshMetric {
  std::shared_ptr<const MetricField> field;
  std::optional<Mesh> refined;  ///< the input refined, when it is coarser than 200k triangles
  Metric discrete;              ///< on `refined`, else on the input
};

RemeshMetric prepare_metric(const RemeshArgs& a, const Mesh& input) {
  RemeshMetric r;
  Metric on_input;
  r.field = make_metric(a.metric, input, &on_input);
  // An expression is checked on the input vertices first: a bad tensor is bad input.
  if (on_input.tensors.empty()) on_input = sample(*r.field, input);
  // The discrete metric resolves the field on 200k triangles where it
  // decides the result (scaling, bounds, gradation); for the memory check
  // alone, 50k suffice.
  const bool shaped =
      a.vertices > 0 || a.hmin > 0 || a.hmax > 0 || a.max_anisotropy > 0 || a.gradation > 0;
  const int resolution = shaped ? 200000 : 50000;
  if (input.n_triangles() < resolution) {
    r.refined = input;
    while (r.refined->n_triangles() < resolution) r.refined = refine_uniform(*r.refined);
    r.discrete = sample(*r.field, *r.refined);
  } else {
    r.discrete = std::move(on_input);
  }
  const Mesh& fine = r.refined ? *r.refined : input;
  if (a.vertices > 0) {
    const double alpha = scale_for_vertices(complexity(fine, r.discrete), a.vertices);
    r.field = std::make_shared<ScaledField>(r.field, alpha);
    for (auto& t : r.discrete.tensors) t = alpha * t;
  }
  const bool bounded = a.hmin > 0 || a.hmax > 0 || a.max_anisotropy > 0;
  if (bounded)
    bound(r.discrete, a.hmin > 0 ? a.hmin : 1e-300, a.hmax > 0 ? a.hmax : 1e300,
          a.max_anisotropy > 0 ? a.max_anisotropy : 1e300);
  if (a.gradation > 0) gradate(fine, r.discrete, a.gradation);
  if (bounded || a.gradation > 0) r.field = std::make_shared<BackgroundMetric>(fine, r.discrete);
  const double c = complexity(fine, r.discrete);
  char text[160];
  std::snprintf(text, sizeof text,
                "the metric (complexity %.3g; bound it with --hmin or scale it with --vertices)",
                c);
  check_vertex_budget(expected_vertices(c), kRemeshBytesPerVertex, text);
  return r;
}

/// The remesh itself; with --vertices N, exactly N vertices. A unit mesh
/// has 2C/√3 vertices plus boundary and corner effects (+18 % at 1,000
/// vertices): when the result is more than 5 % off, the scale is corrected
/// by the achieved count and the input remeshed again (from the result,
/// the band of unit lengths would hide a change of a few %), at most 3
/// times; within 5 %, the remesher splits its longest or collapses its
/// shortest edges to N.
struct RemeshOutcome {
  Mesh mesh;
  RemeshReport report;
  int corrections = 0;
  long count_adjustment = 0;
};

RemeshOutcome remesh_to_target(const Mesh& input, RemeshMetric& metric, const RemeshOptions& o,
                               double vertices) {
  RemeshOutcome out;
  RemeshReport& r = out.report;
  out.mesh = remesh(input, *metric.field, o, &r);
  const int target = o.exact_vertices;
  if (target <= 0) return out;
  double alpha = 1;
  double total = r.time_s, total_acvt = r.acvt_time_s;
  const bool realisable = r.message.rfind("the metric cannot be realised", 0) != 0;
  while (realisable && out.corrections < 3 && out.mesh.n_vertices() != target) {
    alpha *= vertices / out.mesh.n_vertices();
    const auto scaled = std::make_shared<ScaledField>(metric.field, alpha);
    RemeshReport again;
    Mesh next = remesh(input, *scaled, o, &again);
    total += again.time_s;
    total_acvt += again.acvt_time_s;
    out.mesh = std::move(next);
    r = again;
    ++out.corrections;
  }
  if (alpha != 1) metric.field = std::make_shared<ScaledField>(metric.field, alpha);
  out.count_adjustment = r.count_adjustment;
  if (realisable &&
      out.mesh.n_vertices() != target) {  // still more than 5 % off: adjust all the way
    RemeshReport exact;
    match_vertex_count(out.mesh, *metric.field, target, o, &exact);
    total += exact.time_s;
    out.count_adjustment += exact.count_adjustment;
    if (exact.status == RemeshStatus::Degraded && r.status == RemeshStatus::Converged) {
      r.status = RemeshStatus::Degraded;
      r.message = exact.message;
    }
  }
  r.time_s = total;
  r.acvt_time_s = total_acvt;
  return out;
}

/// The pictures asked for, beside `out`; returns their paths.
std::vector<std::string> write_pictures(const RemeshArgs& a, const Mesh& out, const Metric& m) {
  std::vector<std::string> written;
  if (!a.vtu && !a.svg) return written;
  const auto qualities = metric_qualities(out, m);
  const std::string stem = stem_of(a.out);
  if (a.vtu) {
    std::vector<std::array<double, 3>> tensors(m.tensors.size());
    std::vector<double> hmin(m.tensors.size()), hmax(m.tensors.size());
    for (std::size_t v = 0; v < tensors.size(); ++v) {
      const auto& t = m.tensors[v];
      tensors[v] = {t.m11, t.m12, t.m22};
      const auto e = eigen(t);
      hmin[v] = 1 / std::sqrt(e.lambda1);
      hmax[v] = 1 / std::sqrt(e.lambda2);
    }
    write_vtu(out, stem + ".vtu", {{"h_min", hmin}, {"h_max", hmax}}, {{"quality", qualities}},
              {{"metric", tensors}});
    written.push_back(stem + ".vtu");
  }
  if (a.svg) {
    const std::string svg = mesh_svg(out, qualities);
    write_file_atomically(stem + ".svg", [&](std::ostream& os) { os << svg; });
    written.push_back(stem + ".svg");
  }
  return written;
}

}  // namespace

int run_remesh(const RemeshArgs& a) {
  const auto start = Clock::now();
  // Ranges and choices are checked by the command line's validators (cli.cpp).
  COADAPT_CHECK(a.hmin == 0 || a.hmax == 0 || a.hmin <= a.hmax, "--hmin ", a.hmin,
                " is larger than --hmax ", a.hmax);
  if (a.vertices > 0) check_vertex_budget(a.vertices, kRemeshBytesPerVertex, "--vertices");
  if (mesh_file_dimension(a.mesh) == 3) {
    COADAPT_CHECK(a.hmin == 0 && a.hmax == 0 && a.max_anisotropy == 0 && a.gradation == 0 &&
                      a.geometry.empty() && !a.svg,
                  a.mesh,
                  ": on a 3D mesh, remesh takes the metric (--metric, --metric-expr or "
                  "--size-expr), --vertices, --out, --json, --vtu and --quiet only");
    return run_remesh_3d({a.mesh, a.out, a.json, a.metric.metric_expr, a.metric.size_expr,
                          a.metric.sol, a.quiet, a.vtu, a.vertices});
  }
  const Mesh input = read_mesh(a.mesh, a.ridge_angle);
  const double read_s = seconds_since(start);
  auto t = Clock::now();
  RemeshMetric metric = prepare_metric(a, input);
  const double metric_s = seconds_since(t);

  // The boundary to follow: a finer mesh of the same domain, so that chains
  // of remeshes do not drift from a curve the input resolves coarsely.
  std::optional<Mesh> geometry;
  if (!a.geometry.empty()) geometry = read_mesh(a.geometry, a.ridge_angle);
  RemeshOptions o;
  o.geometry = geometry ? &*geometry : nullptr;
  o.acvt.iterations = a.acvt;
  o.acvt.method = a.method == "lloyd" ? AcvtMethod::Lloyd : AcvtMethod::Lbfgs;
  if (!a.quiet && ::isatty(2))
    o.progress = [](const std::string& s) {
      std::fprintf(stderr, "\r\033[K%s", s.c_str()), std::fflush(stderr);
    };
  o.exact_vertices = a.vertices > 0 ? static_cast<int>(std::lround(a.vertices)) : 0;
  const RemeshOutcome result = remesh_to_target(input, metric, o, a.vertices);
  const Mesh& out = result.mesh;
  const RemeshReport& r = result.report;
  if (o.progress) std::fprintf(stderr, "\r\033[K");

  t = Clock::now();
  const Metric m = sample(*metric.field, out);
  const MetricMeshQuality q = measure(out, m);
  const double measure_s = seconds_since(t);
  t = Clock::now();
  write_mesh(out, a.out);
  std::vector<std::string> outputs{a.out};
  for (auto& p : write_pictures(a, out, m)) outputs.push_back(std::move(p));
  const double write_s = seconds_since(t);

  nlohmann::json j = quality_json(q);
  j["time_s"] = seconds_since(start);
  j["remesh_s"] = r.time_s;
  j["acvt_s"] = r.acvt_time_s;
  j["times"] = {{"read_s", read_s},
                {"metric_s", metric_s},
                {"remesh_s", r.time_s},
                {"measure_s", measure_s},
                {"write_s", write_s}};
  j["passes"] = r.passes;
  j["count_corrections"] = result.corrections;
  j["count_adjustment"] = result.count_adjustment;
  j["splits"] = r.splits;
  j["collapses"] = r.collapses;
  j["flips"] = r.flips;
  j["status"] = r.status == RemeshStatus::Converged ? "converged" : "degraded";
  j["message"] = r.message;
  j["acvt"] = {{"method", a.method},
               {"iterations", static_cast<int>(r.acvt.energy.size()) - 1},
               {"energy", r.acvt.energy}};
  j["input"] = {
      {"mesh", a.mesh}, {"n_vertices", input.n_vertices()}, {"n_triangles", input.n_triangles()}};
  j["outputs"] = outputs;
  write_json(j, a.json);
  if (r.status != RemeshStatus::Converged) {
    std::fprintf(
        stderr,
        "coadapt: the remesher did not reach the metric (%s); the best valid mesh was written\n",
        r.message.c_str());
    return 2;
  }
  return 0;
}

int run_quality(const QualityArgs& a) {
  if (mesh_file_dimension(a.mesh) == 3)
    return run_quality_3d(a.mesh, a.json, a.metric.metric_expr, a.metric.size_expr, a.metric.sol);
  const auto start = std::chrono::steady_clock::now();
  const Mesh mesh = read_mesh(a.mesh, a.ridge_angle);
  const auto field = make_metric(a.metric, mesh, nullptr);
  const MetricMeshQuality q = measure(mesh, sample(*field, mesh));
  nlohmann::json j = quality_json(q);
  j["time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  write_json(j, a.json);
  return 0;
}

int run_mesh(const MeshArgs& a) {
  const ProblemFile file = read_problem_file(a.problem, a.sets);
  if (file.problem.dimension == 3) {
    const VolumeMesh m = initial_volume_mesh(file);
    write_volume_mesh(m, a.out);
    const TetQuality q = tet_quality(m);
    std::printf(
        "wrote %s: %d vertices, %d tetrahedra, %d boundary triangles, dihedral angles %.1f-%.1f "
        "deg, mean ratio min %.3f mean %.3f\n",
        a.out.c_str(), m.n_vertices(), m.n_tetrahedra(), m.n_triangles(), q.dihedral_min,
        q.dihedral_max, q.mean_ratio_min, q.mean_ratio_mean);
    return 0;
  }
  const Mesh m = initial_mesh(file);
  write_mesh(m, a.out);
  const auto q = euclidean_quality(m);
  std::printf(
      "wrote %s: %d vertices, %d triangles, %d boundary edges, quality min %.3f mean %.3f\n",
      a.out.c_str(), m.n_vertices(), m.n_triangles(), m.n_edges(), q.quality_min, q.quality_mean);
  return 0;
}

int print_parameters() {
  std::cout << parameter_documentation();
  return 0;
}

int run_convert(const ConvertArgs& a) {
  const auto ext = [](const std::string& p) {
    return std::filesystem::path(p).extension().string();
  };
  COADAPT_CHECK(ext(a.out) == ".mesh" || ext(a.out) == ".msh" || ext(a.out) == ".vtu", a.out,
                ": unknown output format '", ext(a.out), "' (.mesh, .msh or .vtu)");
  if (mesh_file_dimension(a.in) == 2) {
    const Mesh m = read_mesh(a.in);
    write_mesh(m, a.out);
    std::printf("wrote %s: 2D, %d vertices, %d triangles, %d marked edges\n", a.out.c_str(),
                m.n_vertices(), m.n_triangles(), m.n_edges());
  } else {
    const VolumeMesh m = read_volume_mesh(a.in);
    write_volume_mesh(m, a.out);
    std::printf("wrote %s: 3D, %d vertices, %d tetrahedra, %d triangles\n", a.out.c_str(),
                m.n_vertices(), m.n_tetrahedra(), m.n_triangles());
  }
  return 0;
}

}  // namespace coadapt
