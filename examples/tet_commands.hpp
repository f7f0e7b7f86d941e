#pragma once
// `coadapt tetmesh`: a closed surface → a tetrahedral mesh (mesh layer only).
#include <string>
#include <vector>

#include "coadapt/mesh/remesh3.hpp"
#include "coadapt/mesh/tetmesh.hpp"

namespace coadapt {

struct TetMeshArgs {
  std::string surface, out, size_expr, json;
  std::string recovery = "conforming", optimize = "cvdt";
  int cvdt_iterations = TetMeshOptions{}.cvdt_iterations;
  double cvdt_mean_ratio = TetMeshOptions{}.cvdt_mean_ratio;
  std::vector<std::string> holes, regions;  ///< "x,y,z" and "x,y,z,ref"
  bool vtu = false, quiet = false;
};

/// Exit status as in docs/cli.md.
int run_tetmesh(const TetMeshArgs& a);

/// `--metric-expr` (six expressions m11; m12; m13; m22; m23; m33 of x, y,
/// z) and `--size-expr` (one, h) as 3D metrics; a value that is not SPD
/// (not positive) throws InputError naming the point.
MetricFunction3 tensor_expression3(const std::string& text);
MetricFunction3 size_expression3(const std::string& text);

/// The 3D figures of `coadapt quality --mesh` on a 3D mesh (JSON to stdout
/// and to `json` when given); with a metric (`metric_expr`: six expressions
/// of x, y, z, or `size_expr`: one) also the metric figures.
int run_quality_3d(const std::string& mesh, const std::string& json,
                   const std::string& metric_expr = "", const std::string& size_expr = "",
                   const std::string& sol = "");

/// `coadapt remesh` on a 3D mesh: the tetrahedral metric remesher.
struct Remesh3Args {
  std::string mesh, out, json, metric_expr, size_expr, sol;
  bool quiet = false, vtu = false;
  /// > 0: the metric scaled to this vertex count (`expected_vertices3` of
  /// its complexity on the input), then corrected by what a remesh delivered.
  double vertices = 0;
};
int run_remesh_3d(const Remesh3Args& a);

}  // namespace coadapt
