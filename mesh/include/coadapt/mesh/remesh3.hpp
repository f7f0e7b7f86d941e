#pragma once
/// \file remesh3.hpp
/// The tetrahedral metric remesher: local operations driven by a 3D metric,
/// the counterpart of `remesh` in 2D. Edges longer than √2 in the metric are
/// split, edges shorter than 1/√2 collapsed, edges removed and faces swapped
/// (2-3, 3-2 and n → 2n − 4 edge removal) toward better metric quality, and
/// vertices smoothed. Every operation is accepted only when all its new
/// tetrahedra are positively oriented by the exact orientation test.
/// CAD-free: the input's boundary triangles are the geometry; boundary
/// vertices move and collapse only within flat patches (and along straight
/// ridges), so planar boundaries are kept exactly and curved ones keep their
/// input vertices.

#include <functional>
#include <string>

#include "coadapt/mesh/metric3.hpp"
#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt {

/// A metric defined everywhere (an analytic field, `--metric-expr`).
using MetricFunction3 = std::function<Tensor3(const Point3&)>;

struct Remesh3Options {
  int passes = 16;          ///< at most this many split/collapse/swap/smooth rounds
  double ridge_angle = 30;  ///< degrees between boundary normals that make a ridge
  int smooth_sweeps = 1;    ///< smoothing sweeps per round
  /// Boundary faces whose normals differ by less (degrees) count as one flat
  /// patch, within which boundary vertices may move and collapse.
  double flat_angle = 1e-3;
  long long max_vertices = 20'000'000;
  /// When > 0 and the remeshed count ends within `exact_tolerance` of it,
  /// the longest edges (in the metric) are split or the shortest collapsed
  /// until the mesh has exactly this many vertices (or no operation is
  /// valid), before the last quality rounds: equal-count comparisons.
  int exact_vertices = 0;
  double exact_tolerance = 0.05;
  std::function<void(const std::string&)> progress;
};

/// A tetrahedral mesh measured against a metric.
struct MetricQuality3 {
  int vertices = 0, tetrahedra = 0, edges = 0;
  double unit_edge_fraction = 0;  ///< edges of metric length in [1/√2, √2]
  double length_min = 0, length_mean = 0, length_max = 0;
  double quality_min = 0, quality_mean = 0;  ///< mean ratio in the metric (`metric_quality`)
  int quality_below_0_1 = 0;
  double below_10_degrees_share = 0;  ///< tetrahedra with a Euclidean dihedral angle below 10°
  double complexity = 0;              ///< ∫√det M over the mesh (`complexity`)
  double expected_vertices = 0;       ///< `expected_vertices3(complexity)`
};
MetricQuality3 measure_metric_quality3(const VolumeMesh& mesh, const MetricFunction3& metric);

struct Remesh3Report {
  MetricQuality3 quality;
  int splits = 0, collapses = 0, swaps = 0, moves = 0, passes = 0;
  long count_adjustment = 0;  ///< vertices added (> 0) or removed by `exact_vertices`
  double seconds = 0;
};

/// Remeshes `mesh` (validated first; its triangles are the boundary and
/// interface faces, or the hull faces when it lists none) to `metric`.
/// Regions and boundary markers are kept. \throws InputError for an invalid
/// mesh or a metric value that is not SPD (naming the point).
VolumeMesh remesh3(const VolumeMesh& mesh, const MetricFunction3& metric,
                   const Remesh3Options& options = {}, Remesh3Report* report = nullptr);

}  // namespace coadapt
