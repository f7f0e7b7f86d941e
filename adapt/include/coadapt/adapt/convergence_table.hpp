#pragma once
/// \file convergence_table.hpp
/// One row per cycle (`CycleRecord`), the study they form (`StudyReport`),
/// convergence rates, and the table/report files of docs/cli.md.

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "coadapt/adapt/diagnostics.hpp"
#include "coadapt/solver/linear_solver.hpp"

namespace coadapt {

struct MeshQualityRecord {
  double quality_min = 0, quality_mean = 0;
  std::optional<double> unit_edge_fraction;  ///< only when the mesh was built for a metric
  /// Huang's alignment and equidistribution against that metric (max, L² average).
  std::optional<double> alignment_max, alignment_l2, equidistribution_max, equidistribution_l2;
  double anisotropy_max = 0, max_angle_deg = 0;  ///< 3D: the largest dihedral angle
  std::optional<double> min_dihedral_deg;        ///< 3D only
};

struct CycleTimes {
  double mesh_s = 0, assemble_s = 0, solve_s = 0, estimate_s = 0, total_s = 0;
};

/// One cycle of a convergence study.
struct CycleRecord {
  int cycle = 0;
  int n_vertices = 0, n_cells = 0, n_dofs = 0;
  std::optional<double> error_L2, error_H1;     ///< when an exact solution is known
  std::optional<double> error_energy;           ///< ‖K^{1/2}∇(u − u_h)‖, likewise
  std::optional<double> estimate, effectivity;  ///< when an estimator ran
  SolveReport solver;
  MeshQualityRecord mesh_quality;
  CycleTimes times;
  std::string decision;          ///< co-adaptation decision, "" when none
  std::string remesh_message;    ///< why the remesher did not reach the metric ("" when it did)
  CycleDiagnostics diagnostics;  ///< what the loop measured beside the row
  std::optional<PolicyNumbers> policy;  ///< the numbers behind the decision, when the policy ran
};

/// A co-adapted loop against the error-only one (report.json's `comparison`).
struct Comparison {
  bool warm_start = false;  ///< the error-only loop's solver practice
  std::string stopping;     ///< "balanced" | "tolerance"
  std::string norm;         ///< the norm the errors are compared in: "L2", "H1" or "estimate"
  /// Error-only's cumulative time over the co-adapted loop's to reach the
  /// larger of the two final errors (log–log interpolated along each loop;
  /// empty when a loop never reaches it).
  std::optional<double> total_time_ratio, solve_time_ratio;
};

/// A whole study: what `report.json` holds.
struct StudyReport {
  std::string command;  ///< "solve" | "adapt" | "demo"
  std::string problem;  ///< problem file, or "(embedded)"
  int dimension = 2;    ///< of the domain: 2 (cells are triangles) or 3 (tetrahedra)
  std::vector<std::pair<std::string, std::string>> parameters;
  std::vector<CycleRecord> cycles;
  std::optional<Comparison> comparison;  ///< adapt with Co-adaptation/compare
};

/// The first numerical failure of a study, for the exit status: 2 when a
/// cycle's linear solve did not converge or its remesher could not reach
/// the metric (the message names the cycle and what failed), else 0.
struct StudyFailure {
  int status = 0;
  std::string message;
};
StudyFailure study_failure(const StudyReport& report);

/// The equal-error comparison of a co-adapted and an error-only study: the
/// errors in `norm` ("L2" or "H1"; the estimates without an exact
/// solution), cumulative costs from cycle 1 on (cycle 0 is the same in both).
Comparison compare_at_equal_error(const StudyReport& coadapted, const StudyReport& error_only,
                                  const std::string& norm);

/// Least-squares slope of log(error) against log(n) over the points with
/// both positive and finite; NaN with fewer than two such points.
double convergence_rate(const std::vector<double>& n, const std::vector<double>& error);

/// Rate of "error_L2" or "error_H1" against n_dofs over the cycles
/// [first, end) (first < 0 counts from the end); NaN when unavailable.
double study_rate(const StudyReport& report, const std::string& column, int first = 0);

/// The convergence table as markdown (with a rates line), CSV, and the
/// report.json document of docs/cli.md.
std::string to_markdown(const StudyReport& report);
std::string to_csv(const StudyReport& report);
std::string to_json(const StudyReport& report, const std::string& version);

/// Side-by-side summary of a co-adapted and an error-only run: per cycle
/// vertices, errors, AMG iterations, cumulative solve and total seconds, and
/// the final ratios (comparison.md).
std::string comparison_markdown(const StudyReport& coadapted, const StudyReport& error_only);

/// Writes table.md, table.csv and report.json into `dir` (atomically), and
/// the JSON also to `json_copy` when not empty.
void write_report_files(const StudyReport& report, const std::string& dir,
                        const std::string& json_copy = "");

}  // namespace coadapt
