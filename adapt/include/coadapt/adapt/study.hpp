#pragma once
/// \file study.hpp
/// Convergence studies driven by a problem file.

#include <functional>
#include <string>

#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/mesh/mesh.hpp"
#include "coadapt/solver/parameters.hpp"

namespace coadapt {

struct StudyOptions {
  std::string output_dir = "out";  ///< where the cycle files go
  bool write_cycle_files = true;   ///< cycle-K.mesh/.sol/.vtu, mesh-K.svg
  /// Called with a one-line status ("cycle 2/5: solve") as phases start.
  std::function<void(const std::string&)> progress;
};

/// Bytes per mesh vertex of a solve cycle (mesh, FE system, AMG hierarchy,
/// recovery), measured ≈ 2.5 KiB for P1 at 10⁶ DoFs and rounded up; P2 has
/// about four times the DoFs.
/// In 3D a vertex has about 15 P1 neighbours (7 in 2D) and 7 P2 degrees of
/// freedom of ≈ 50 couplings each; measured ≈ 5 KiB (P1) and 40 KiB (P2) at
/// 3·10⁵ vertices, rounded up.
inline double solve_bytes_per_vertex(int degree, int dimension = 2) {
  if (dimension == 3) return degree == 2 ? 65536 : 8192;
  return degree == 2 ? 16384 : 4096;
}

/// Convergence study under uniform refinement: cycle k solves on the initial
/// mesh refined k times, for k = 0 … Adaptation/cycles − 1 (in 3D each
/// refinement splits every tetrahedron into 8). Solver failures
/// do not stop the study; they are in each cycle's `solver.status`.
StudyReport run_uniform_study(const ProblemFile& file, const StudyOptions& options);

}  // namespace coadapt
