#pragma once
/// \file parameters.hpp
/// The problem file (deal.II ParameterHandler `.prm`, or `.json`): every
/// entry declared once with its default, range and documentation.

#include <string>
#include <utility>
#include <vector>

#include "coadapt/mesh/remesh.hpp"
#include "coadapt/mesh/volume_mesh.hpp"
#include "coadapt/solver/linear_solver.hpp"
#include "coadapt/solver/problem.hpp"

namespace coadapt {

struct DiscretizationOptions {
  int degree = 1;
};
struct MeshOptions {
  double initial_size = 0.1;
  double ridge_angle = 45;  ///< degrees (`TriangulateOptions::ridge_angle`)
};
struct AdaptationOptions {
  int cycles = 8;
  double initial_complexity = 500;
  double complexity_growth = 2;
  std::string norm = "L2";
  std::string hessian_recovery = "least-squares";
  double h_min = 1e-6;
  double h_max = 1;
  double max_anisotropy = 1e4;
  double gradation = 1.5;
  std::string estimator = "zz";
  std::string gradient_recovery = "ppr";
  int acvt_iterations = AcvtOptions{}.iterations;
  /// Each cycle's mesh has exactly the target count when the remesher ends
  /// within this share of it (0: counts as they come).
  double exact_count_tolerance = 0.08;
  /// Raise the metric where the residual indicator exceeds the mean by far
  /// (singularities the recovered Hessian under-resolves), both loops.
  bool estimator_grading = true;
};
struct CoadaptationOptions {
  bool enabled = true;
  int target_iterations = 15;
  double initial_alignment = 0;
  bool feedback = true;
  bool compare = true;
  double min_quality = 0.3;
  bool warm_start = true;
  /// Balanced stopping: the AMG-PCG solve of a cycle ends once its
  /// algebraic error, bounded in the adaptation norm, is at most this share
  /// of the discretization error predicted from the previous cycle's
  /// estimates (0: every solve to Solver/tolerance).
  /// 0.001, not 0.1 or 0.01: the next metric is recovered from u_h's second
  /// derivatives, which amplify the algebraic error where u_h is nearly
  /// linear (a global balance is not a local one; docs/policy.md).
  double stopping_share = 0.001;
  int cg_diagnostic_iterations = 3000;
  /// The error-only loop's solver practice: "fair" gives it the co-adapted
  /// loop's warm start and balanced stopping (only the mesh-shape and AMG
  /// feedback differ); "naive" solves every cycle cold to Solver/tolerance.
  std::string baseline = "fair";
};
struct OutputOptions {
  bool vtu = true;
  bool plots = true;
};

/// Everything a problem file says, with effective values (file, then `--set`).
struct ProblemFile {
  std::string path;      ///< the file read ("" for the embedded demo)
  std::string base_dir;  ///< directory relative paths are taken from
  ProblemSpec problem;
  DiscretizationOptions discretization;
  MeshOptions mesh;
  AdaptationOptions adaptation;
  CoadaptationOptions coadaptation;
  LinearSolverOptions solver;
  OutputOptions output;
  /// Every entry as ("Subsection/key", value), in declaration order.
  std::vector<std::pair<std::string, std::string>> entries;
};

/// Reads a problem file (`.prm`, or `.json` in deal.II's JSON layout) and
/// applies `overrides` ("Subsection/key=value"). Unknown keys, values outside
/// their range and unparsable expressions throw `InputError` naming the file,
/// line (when known), key and value.
ProblemFile read_problem_file(const std::string& path,
                              const std::vector<std::string>& overrides = {});

/// The same for problem-file text held in memory (`name` appears in messages).
ProblemFile parse_problem_text(const std::string& text, const std::string& name,
                               const std::vector<std::string>& overrides = {});

/// The initial mesh of a problem file: its `Problem/domain` meshed by
/// `triangulate` with `Mesh/initial size`, or a `.mesh`/`.msh` file read as it is.
/// \throws InputError for a 3D domain.
Mesh initial_mesh(const ProblemFile& file);

/// The initial mesh of a 3D problem file (`Problem/domain` 3D, see
/// `initial_volume_mesh(spec, base_dir, size)`), with edges of about
/// `Mesh/initial size`. \throws InputError for a 2D domain.
VolumeMesh initial_volume_mesh(const ProblemFile& file);

/// Every parameter with its default, range and one line of documentation,
/// in problem-file syntax. The defaults are those of the option structs'
/// in-class initialisers, the only place they are written.
std::string parameter_documentation();

/// Every parameter as ("Subsection/key", its value in `file` as problem-file
/// text), in declaration order.
std::vector<std::pair<std::string, std::string>> parameter_values(const ProblemFile& file);

}  // namespace coadapt
