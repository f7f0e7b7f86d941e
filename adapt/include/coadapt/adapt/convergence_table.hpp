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
  double anisotropy_max = 0, max_angle_deg = 0;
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
  std::string decision;                 ///< co-adaptation decision, "" when none
  CycleDiagnostics diagnostics;         ///< what the loop measured beside the row
  std::optional<PolicyNumbers> policy;  ///< the numbers behind the decision, when the policy ran
};

/// A whole study: what `report.json` holds.
struct StudyReport {
  std::string command;  ///< "solve" | "adapt" | "demo"
  std::string problem;  ///< problem file, or "(embedded)"
  std::vector<std::pair<std::string, std::string>> parameters;
  std::vector<CycleRecord> cycles;
};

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
