#pragma once
// The mesh commands of the coadapt driver: mesh, remesh, quality, convert,
// and the parameter listing; none loads deal.II or MPI.
#include <memory>
#include <string>
#include <vector>

#include "coadapt/mesh/metric.hpp"
#include "coadapt/mesh/remesh.hpp"

namespace coadapt {

struct MetricArgs {
  std::string sol, metric_expr, size_expr;
};

struct RemeshArgs {
  std::string mesh, out, json, method = "lbfgs";
  std::string geometry;  ///< a mesh whose boundary new boundary points follow (empty: the input's)
  MetricArgs metric;
  int acvt = AcvtOptions{}.iterations;
  double vertices = 0;
  double hmin = 0, hmax = 0, max_anisotropy = 0, gradation = 0;  ///< 0: not given
  double ridge_angle = kRidgeAngle;  ///< degrees: sharper turns of the boundary are corners
  bool vtu = false, svg = false;     ///< pictures beside --out, only when asked
  bool quiet = false;
};

struct MeshArgs {
  std::string problem, out;
  std::vector<std::string> sets;
};

struct ConvertArgs {
  std::string in, out;
};

struct QualityArgs {
  std::string mesh, json;
  double ridge_angle = kRidgeAngle;
  MetricArgs metric;
};

/// The metric field the options describe (exactly one must be given); for a
/// .sol file, also its tensors on `mesh` when `on_mesh` is given.
std::shared_ptr<const MetricField> make_metric(const MetricArgs& a, const Mesh& mesh,
                                               Metric* on_mesh = nullptr);

/// Exit status as in docs/cli.md (2 when the remesher could not reach the metric).
int run_remesh(const RemeshArgs& a);
int run_quality(const QualityArgs& a);
/// `coadapt mesh PROBLEM --out MESH`: the problem's initial mesh.
int run_mesh(const MeshArgs& a);
/// `coadapt --print-parameters`.
int print_parameters();
/// `coadapt convert IN OUT`: a 2D or 3D mesh between .mesh, .msh (and .vtu out).
int run_convert(const ConvertArgs& a);

}  // namespace coadapt
