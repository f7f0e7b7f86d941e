#include "cli.hpp"

#include <cstdio>
#include <new>
#include <sstream>

#include "coadapt/common/error.hpp"

namespace coadapt::cli {

namespace {

/// A number >= lo (or > lo when `strict`): CLI::Range has no open upper end.
CLI::Validator at_least(double lo, bool strict = false) {
  std::ostringstream d;
  d << "NUMBER " << (strict ? ">" : ">=") << " " << lo;
  return CLI::Validator(
      [lo, strict](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v)) return "'" + text + "' is not a number";
        if (strict ? v > lo : v >= lo) return std::string();
        std::ostringstream m;
        m << text << " must be " << (strict ? "> " : ">= ") << lo;
        return m.str();
      },
      d.str());
}

void add_study_options(CLI::App* cmd, StudyArgs& a) {
  cmd->add_option("--set", a.sets,
                  "override a problem-file entry: \"Subsection/key=value\" (repeatable)");
  cmd->add_option("--output", a.output, "output directory")->capture_default_str();
  cmd->add_option("--json", a.json, "also write the report JSON to this file");
  cmd->add_flag("--quiet", a.quiet, "no progress display");
}

void add_metric_options(CLI::App* cmd, MetricArgs& a) {
  auto* sol =
      cmd->add_option(
             "--metric", a.sol,
             "metric at the mesh vertices: medit .sol, tensor (m11 m12 m22) or scalar size h")
          ->check(CLI::ExistingFile);
  auto* expr = cmd->add_option("--metric-expr", a.metric_expr,
                               "metric \"m11; m12; m22\" as expressions of x, y");
  auto* size =
      cmd->add_option("--size-expr", a.size_expr,
                      "sizes \"h1; h2; theta\": M = R(theta) diag(h1^-2, h2^-2) R(theta)^T");
  sol->excludes(expr)->excludes(size);
  expr->excludes(size);
}

}  // namespace

CommandLine::CommandLine() {
  app.set_version_flag("--version", COADAPT_VERSION);
  app.add_flag("--print-parameters", print_parameters,
               "list every problem-file parameter with its default, range and documentation");
  app.add_flag("--verbose", verbose,
               "print the effective options of the command before running it");
  app.require_subcommand(0, 1);

  demo_cmd = app.add_subcommand(
      "demo",
      "run the embedded default: the co-adaptation loop on the smooth-aniso problem "
      "(docs/benchmarks.md), beside the error-only loop");
  add_study_options(demo_cmd, demo);

  solve_cmd = app.add_subcommand("solve",
                                 "convergence study under uniform refinement "
                                 "(cycle k = k uniform refinements; count = Adaptation/cycles)");
  solve_cmd->add_option("problem", solve.problem, "problem file (.prm or .json)")->required();
  add_study_options(solve_cmd, solve);

  adapt_cmd = app.add_subcommand("adapt",
                                 "the co-adaptation loop (with Co-adaptation/compare, also the "
                                 "error-only loop into OUTPUT/error-only and work-precision.svg)");
  adapt_cmd->add_option("problem", adapt.problem, "problem file (.prm or .json)")->required();
  add_study_options(adapt_cmd, adapt);

  mesh_cmd = app.add_subcommand("mesh", "write the initial domain mesh of a problem file");
  mesh_cmd->add_option("problem", mesh.problem, "problem file (.prm or .json)")->required();
  mesh_cmd->add_option("--out", mesh.out, "output mesh (.mesh, .msh or .vtu)")->required();
  mesh_cmd->add_option("--set", mesh.sets, "override a problem-file entry (repeatable)");

  remesh_cmd = app.add_subcommand(
      "remesh", "unit mesh of a metric: local operations, then ACVT optimisation");
  auto& r = remesh;
  remesh_cmd->add_option("--mesh", r.mesh, "input mesh (.mesh or .msh)")
      ->required()
      ->check(CLI::ExistingFile);
  remesh_cmd->add_option("--out", r.out, "output mesh (.mesh or .msh)")->required();
  add_metric_options(remesh_cmd, r.metric);
  remesh_cmd->add_option("--acvt", r.acvt, "ACVT iterations (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  remesh_cmd->add_option("--method", r.method, "ACVT method")
      ->capture_default_str()
      ->check(CLI::IsMember({"lloyd", "lbfgs"}));
  remesh_cmd
      ->add_option("--vertices", r.vertices, "scale the metric to this target vertex count (>= 3)")
      ->check(at_least(3));
  remesh_cmd->add_option("--hmin", r.hmin, "smallest edge length (bounds the metric)")
      ->check(CLI::PositiveNumber);
  remesh_cmd->add_option("--hmax", r.hmax, "largest edge length (bounds the metric)")
      ->check(CLI::PositiveNumber);
  remesh_cmd->add_option("--max-anisotropy", r.max_anisotropy, "largest ratio of the sizes")
      ->check(at_least(1));
  remesh_cmd->add_option("--gradation", r.gradation, "size growth per unit metric length (Alauzet)")
      ->check(at_least(1, true));
  remesh_cmd
      ->add_option("--ridge-angle", r.ridge_angle,
                   "degrees: where the boundary turns by more (or markers meet) is a corner, "
                   "elsewhere a smooth curve that new boundary points follow")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 180.0));
  remesh_cmd
      ->add_option("--geometry", r.geometry,
                   "a mesh of the same domain whose boundary new boundary points follow "
                   "(default: the input's)")
      ->check(CLI::ExistingFile);
  remesh_cmd->add_option("--json", r.json, "also write the report JSON to this file");
  remesh_cmd->add_flag("--vtu", r.vtu,
                       "also write OUT's stem .vtu: the mesh with its metric and quality");
  remesh_cmd->add_flag("--svg", r.svg,
                       "also write OUT's stem .svg: the mesh drawn, coloured by quality");
  remesh_cmd->add_flag("--quiet", r.quiet, "no progress display");

  quality_cmd = app.add_subcommand(
      "quality",
      "measure a 2D mesh against a metric (docs/benchmarks.md measures), or a 3D mesh's tetrahedra "
      "(dihedral angles, radius and mean ratios; no metric)");
  quality_cmd->add_option("--mesh", quality.mesh, "mesh (.mesh or .msh)")
      ->required()
      ->check(CLI::ExistingFile);
  add_metric_options(quality_cmd, quality.metric);
  quality_cmd->add_option("--ridge-angle", quality.ridge_angle, "degrees (as remesh)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 180.0));
  quality_cmd->add_option("--json", quality.json, "also write the report JSON to this file");

  tetmesh_cmd = app.add_subcommand(
      "tetmesh",
      "tetrahedral mesh of the volume a closed surface bounds: Delaunay insertion, conforming "
      "recovery of the surface, refinement to the size, CVDT optimisation, sliver removal");
  auto& t = tetmesh;
  tetmesh_cmd->add_option("surface", t.surface, "closed surface (.mesh, .stl or .off)")
      ->required()
      ->check(CLI::ExistingFile);
  tetmesh_cmd->add_option("--out", t.out, "output mesh (.mesh, .msh or .vtu)")->required();
  tetmesh_cmd->add_option("--size-expr", t.size_expr,
                          "target edge length h(x, y, z) (default: the surface's edge lengths, "
                          "interpolated)");
  tetmesh_cmd->add_option("--recovery", t.recovery, "boundary recovery")
      ->capture_default_str()
      ->check(CLI::IsMember({"conforming", "constrained"}));
  tetmesh_cmd->add_option("--optimize", t.optimize, "optimisation after refinement")
      ->capture_default_str()
      ->check(CLI::IsMember({"cvdt", "none"}));
  tetmesh_cmd
      ->add_option("--cvdt-iterations", t.cvdt_iterations, "at most this many Lloyd iterations")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  tetmesh_cmd
      ->add_option(
          "--cvdt-mean-ratio", t.cvdt_mean_ratio,
          "stop the Lloyd iterations once the mean ratio's mean reaches this (0: run them all)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  tetmesh_cmd->add_option("--hole", t.holes, "a point x,y,z inside a hole (repeatable)");
  tetmesh_cmd->add_option("--region", t.regions,
                          "a point and reference x,y,z,ref of a region (repeatable; default: "
                          "regions 1, 2, ... from the outside in)");
  tetmesh_cmd->add_option("--json", t.json, "also write the report JSON to this file");
  tetmesh_cmd->add_flag("--vtu", t.vtu, "also write OUT's stem .vtu");
  tetmesh_cmd->add_flag("--quiet", t.quiet, "no progress display and no summary line");

  surfmesh_cmd = app.add_subcommand(
      "surfmesh",
      "surface mesh by anisotropic centroidal Voronoi tessellation restricted to the surface: "
      "remeshing to the metric, then Lloyd or L-BFGS on the ACVT energy with metric-Delaunay "
      "flips");
  auto& s = surfmesh;
  surfmesh_cmd
      ->add_option("input", s.input,
                   "triangulated surface taken as the geometry (.mesh, .stl, .off)")
      ->check(CLI::ExistingFile);
  surfmesh_cmd->add_option("--implicit", s.implicit,
                           "the surface f(x, y, z) = 0 (outside where f > 0), with --box");
  surfmesh_cmd->add_option("--box", s.box, "x0,x1,y0,y1,z0,z1: where --implicit's zero is sought");
  surfmesh_cmd->add_option("--shape", s.shape,
                           "built-in surface: torus(R,r), sphere(r), ellipsoid(a,b,c), saddle(L)");
  surfmesh_cmd->add_option("--out", s.out, "output surface (.mesh, .stl or .off)")->required();
  surfmesh_cmd->add_option("--size-expr", s.size_expr, "isotropic size h(x, y, z)");
  surfmesh_cmd->add_option("--metric-expr", s.metric_expr,
                           "tensor m11; m12; m13; m22; m23; m33 of x, y, z (restricted to the "
                           "tangent planes)");
  surfmesh_cmd
      ->add_option("--chordal", s.chordal,
                   "curvature metric for this chordal deviation (sizes sqrt(3 eps/|k|))")
      ->check(CLI::PositiveNumber);
  surfmesh_cmd->add_option("--hmin", s.h_min, "--chordal: smallest size (default diagonal/1e4)")
      ->check(CLI::PositiveNumber);
  surfmesh_cmd->add_option("--hmax", s.h_max, "--chordal: largest size (default diagonal/10)")
      ->check(CLI::PositiveNumber);
  surfmesh_cmd->add_option("--max-anisotropy", s.max_anisotropy, "--chordal: largest size ratio")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e6));
  surfmesh_cmd
      ->add_option("--ridge-angle", s.ridge_angle,
                   "INPUT: edges whose dihedral angle exceeds this (degrees) are kept")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 180.0));
  surfmesh_cmd->add_option("--vertices", s.vertices, "exactly this many vertices (metric scaled)")
      ->check(CLI::Range(4, 100000000));
  surfmesh_cmd->add_option("--method", s.method, "ACVT optimisation")
      ->capture_default_str()
      ->check(CLI::IsMember({"lbfgs", "lloyd"}));
  surfmesh_cmd->add_option("--iterations", s.iterations, "ACVT iterations")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  surfmesh_cmd->add_option("--json", s.json, "also write the report JSON to this file");
  surfmesh_cmd->add_flag("--vtu", s.vtu, "also write OUT's stem .vtu");
  surfmesh_cmd->add_flag("--quiet", s.quiet, "no progress display and no report on stdout");

  convert_cmd = app.add_subcommand(
      "convert",
      "read a 2D or 3D mesh (.mesh or .msh), validate it, write it (.mesh, .msh or .vtu)");
  convert_cmd->add_option("in", convert.in, "input mesh (.mesh or .msh)")
      ->required()
      ->check(CLI::ExistingFile);
  convert_cmd->add_option("out", convert.out, "output mesh (.mesh, .msh or .vtu)")->required();
}

bool CommandLine::needs_fem() const {
  return !print_parameters && !(*mesh_cmd || *remesh_cmd || *quality_cmd || *convert_cmd ||
                                *tetmesh_cmd || *surfmesh_cmd);
}

std::string CommandLine::effective_options() const {
  std::ostringstream o;
  for (const auto* cmd : app.get_subcommands()) {
    o << "# coadapt " << cmd->get_name() << ": effective options\n";
    for (const auto* opt : cmd->get_options()) {
      if (opt->get_name() == "--help") continue;
      const auto values = opt->reduced_results();
      std::string v;
      if (opt->get_expected_max() == 0) {
        v = opt->count() > 0 ? "true" : "false";  // a flag
      } else if (!values.empty()) {
        for (std::size_t i = 0; i < values.size(); ++i) v += (i ? " " : "") + values[i];
      } else {
        v = opt->get_default_str();
      }
      o << opt->get_name() << " = " << (v.empty() ? "(not given)" : v) << "\n";
    }
  }
  return o.str();
}

int parse(CommandLine& cl, int argc, char** argv) {
  try {
    cl.app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return cl.app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return cl.app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return cl.app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "coadapt: %s (see coadapt --help)\n", e.what());
    return 1;
  }
  return -1;
}

int guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::fprintf(stderr, "coadapt: %s\n", e.what());
    return 1;
  } catch (const NumericalError& e) {
    std::fprintf(stderr, "coadapt: numerical failure: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "coadapt: out of memory (reduce the problem size)\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coadapt: internal error: %s\n", e.what());
    return 3;
  }
}

}  // namespace coadapt::cli
