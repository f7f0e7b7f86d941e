#pragma once
// The remesh and quality commands of the coadapt driver.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <memory>
#include <string>

#include "coadapt/mesh/metric.hpp"
#include "coadapt/mesh/remesh.hpp"

namespace coadapt {

struct MetricArgs {
  std::string sol, metric_expr, size_expr;
};

struct RemeshArgs {
  std::string mesh, out, json, method = "lbfgs";
  MetricArgs metric;
  int acvt = AcvtOptions{}.iterations;
  double vertices = 0;
  double hmin = 0, hmax = 0, max_anisotropy = 0, gradation = 0;  ///< 0: not given
  bool quiet = false;
};

struct ConvertArgs {
  std::string in, out;
};

struct QualityArgs {
  std::string mesh, json;
  MetricArgs metric;
};

/// --metric / --metric-expr / --size-expr.
void add_metric_options(CLI::App* cmd, MetricArgs& a);
/// The metric field the options describe (exactly one must be given).
std::shared_ptr<const MetricField> make_metric(const MetricArgs& a, const Mesh& mesh);

/// Exit status as in INTERFACE.md (2 when the remesher could not reach the metric).
int run_remesh(const RemeshArgs& a);
int run_quality(const QualityArgs& a);
/// `coadapt convert IN OUT`: a 2D or 3D mesh between .mesh, .msh (and .vtu out).
int run_convert(const ConvertArgs& a);

}  // namespace coadapt
