#pragma once
// The remesh and quality commands of the coadapt driver.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <memory>
#include <string>

#include "coadapt/mesh/metric.hpp"

namespace coadapt {

struct MetricArgs {
  std::string sol, metric_expr, size_expr;
};

struct RemeshArgs {
  std::string mesh, out, json, method = "lbfgs";
  MetricArgs metric;
  int acvt = 10;
  double vertices = 0;
  bool quiet = false;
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

}  // namespace coadapt
