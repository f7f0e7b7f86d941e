#pragma once
// `coadapt surfmesh`: ACVT surface meshing (mesh layer only).
#include <string>

namespace coadapt {

struct SurfMeshArgs {
  std::string input, implicit, box, shape, out, json;
  std::string size_expr, metric_expr;
  double chordal = 0, h_min = 0, h_max = 0, max_anisotropy = 10, ridge_angle = 45;
  int vertices = 0, iterations = 20;
  std::string method = "lbfgs";
  bool vtu = false, quiet = false;
};

/// Exit status as in docs/cli.md.
int run_surfmesh(const SurfMeshArgs& a);

}  // namespace coadapt
