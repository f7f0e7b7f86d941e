#pragma once
/// \file remesh.hpp
/// The anisotropic remesher (unit mesh of a metric by local operations, then
/// the ACVT of acvt.hpp) and the metric measures of docs/benchmarks.md.

#include <functional>
#include <string>
#include <vector>

#include "coadapt/mesh/acvt.hpp"
#include "coadapt/mesh/metric.hpp"

namespace coadapt {

/// The measures of a mesh against a vertex metric (docs/benchmarks.md).
struct MetricMeshQuality {
  int n_vertices = 0, n_triangles = 0;
  double complexity = 0;          ///< ∫√det M over the mesh
  double expected_vertices = 0;   ///< 2C/√3
  double unit_edge_fraction = 0;  ///< share of edges with ℓ_M ∈ [1/√2, √2]
  double edge_length_min = 0, edge_length_mean = 0, edge_length_max = 0;
  double quality_min = 0, quality_mean = 0;  ///< q_M with the mean vertex tensor
  int inverted = 0;                          ///< triangles with orient2d ≤ 0 (exact)
  int quality_below_0_3 = 0;                 ///< triangles with q_M < 0.3
  int n_edges = 0;
  int edges_far = 0;  ///< edges with ℓ_M < 1/(2√2) or > 2√2
  /// Huang's measures with M̄_K, F_K the map from the unit equilateral
  /// triangle: alignment tr(F_KᵀM̄_KF_K) / (2 det F_K √det M̄_K) ≥ 1 (1 for K
  /// equilateral in M̄_K) and equidistribution det F_K √det M̄_K / its mean
  /// over the mesh (1 where K holds its share of the complexity); their
  /// largest value and L² average √(mean of the squares).
  double alignment_max = 0, alignment_l2 = 0;
  double equidistribution_max = 0, equidistribution_l2 = 0;
};

/// Measures `mesh` against the vertex metric `metric` (#V tensors).
MetricMeshQuality measure(const Mesh& mesh, const Metric& metric);

/// Per-triangle metric quality (#T values).
std::vector<double> metric_qualities(const Mesh& mesh, const Metric& metric);

enum class RemeshStatus { Converged, Degraded };

struct RemeshOptions {
  int max_passes = 30;       ///< split/collapse/flip/smooth passes at most (termination)
  int smoothing_sweeps = 2;  ///< smoothing sweeps per pass
  AcvtOptions acvt;          ///< the final ACVT optimisation (iterations = 0: none)
  /// The metric is multiplied by this factor while remeshing: unit meshes
  /// are not made of equilateral unit triangles, and without it they carry
  /// about 4.5 % more vertices than 2C/√3 (measured by bench_remesh).
  double density_correction = 0.955;
  /// Vertex count at which the remesher stops with an `InputError` (a metric
  /// asking for more than memory holds); 0: `vertex_budget(kRemeshBytesPerVertex)`.
  double max_vertices = 0;
  /// Exactly this many vertices (0: off): when the mesh ends within
  /// `exact_tolerance` of it, the longest edges are split or the shortest
  /// collapsed to reach it (`match_vertex_count`); further off, the count is
  /// left as it is (the caller rescales the metric and remeshes: adjusting
  /// more than a few % costs quality).
  int exact_vertices = 0;
  double exact_tolerance = 0.05;
  /// The mesh whose boundary the result follows: new boundary points are
  /// projected onto the arcs through its boundary vertices (null: the
  /// input's). The adaptation loop passes its initial mesh, so that the
  /// geometry does not drift as the meshes coarsen and refine.
  const Mesh* geometry = nullptr;
  /// Called with a one-line status at each pass.
  std::function<void(const std::string&)> progress;
};

struct RemeshReport {
  RemeshStatus status = RemeshStatus::Converged;
  std::string message;  ///< what was not reached, when Degraded
  int passes = 0;
  long splits = 0, collapses = 0, flips = 0, moves = 0;
  long count_adjustment = 0;  ///< vertices added (> 0) or removed by `exact_vertices`
  /// Smallest metric quality of the result, with the metric at its vertices
  /// as the remesher holds it (no sampling; `measure` gives the same up to
  /// the metric's interpolation between the vertices).
  double quality_min = 0;
  double time_s = 0, acvt_time_s = 0;
  AcvtReport acvt;
};

/// Unit mesh of `metric` from `mesh` by local operations: split edges with
/// ℓ_M > √2, collapse edges with ℓ_M < 1/√2, metric Delaunay flips and
/// smoothing, then the ACVT optimisation. Corners and required vertices stay,
/// boundary vertices slide along their segments, markers and regions survive.
/// Exact orientation tests: never an inverted or degenerate element. Bounded
/// passes; deterministic. The result is validated. When the passes end with
/// more than 0.1 % of the edges a factor 2 outside [1/√2, √2] or fewer than
/// 90 % unit edges, or the metric has no unit mesh (8× the vertices its
/// complexity asks for), the best mesh is returned with status Degraded.
Mesh remesh(const Mesh& mesh, const MetricField& metric, const RemeshOptions& options = {},
            RemeshReport* report = nullptr);

/// Brings `mesh`, a unit mesh of `metric` (from `remesh`), to exactly
/// `target` vertices: splits its longest edges or collapses its shortest
/// ones (spread over the mesh: an edge whose endpoint an earlier change of
/// the same round touched waits for the next round), then flips and
/// smooths what changed. Meant for counts within a few % of the mesh's
/// (`remesh` on a metric scaled to the target lands within 2–5 %); every
/// operation keeps the mesh valid (exact orientation), the result is
/// validated. Returns the achieved count: `target` unless no valid split
/// or collapse was left (then the report's status is Degraded, with why).
int match_vertex_count(Mesh& mesh, const MetricField& metric, int target,
                       const RemeshOptions& options = {}, RemeshReport* report = nullptr);

/// Reconnects `mesh` by Delaunay flips in `metric` (the interior edges that
/// carry no marker; vertices stay) to a fixed point, at most `max_sweeps`
/// sweeps. In a constant metric this is the Delaunay triangulation of the
/// vertices in that metric (an affine image of the Euclidean one), so it
/// terminates; with M = K⁻¹ it makes the P1 stiffness matrix of −∇·(K∇u)
/// an M-matrix on the interior edges. Exact orientation tests: no flip
/// inverts a triangle. Returns the number of flips.
long delaunay_reconnect(Mesh& mesh, const MetricField& metric, int max_sweeps = 200);

}  // namespace coadapt
