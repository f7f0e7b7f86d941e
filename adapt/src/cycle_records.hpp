#pragma once
// What the uniform studies and the 3D loop each record of a cycle: the exact
// errors, the 3D ZZ and residual estimates and mesh figures, and the 3D cycle files.
// Private to coadapt::adapt.

#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/adapt/estimators3.hpp"
#include "coadapt/adapt/recovery3.hpp"
#include "coadapt/solver/fe_problem3.hpp"
#include "coadapt/solver/parameters.hpp"

namespace coadapt::detail {

/// The exact errors of `fe` (2D or 3D) into `rec`, with their integration
/// time; returns the H¹ error per cell.
template <class Fe>
std::vector<double> record_errors(const Fe& fe, CycleRecord& rec) {
  const auto t = std::chrono::steady_clock::now();
  const ErrorNorms e = fe.errors();
  rec.error_L2 = e.L2;
  rec.error_H1 = e.H1;
  rec.error_energy = e.energy;
  std::vector<double> cell_error(e.cell_H1_squared.size());
  for (std::size_t i = 0; i < cell_error.size(); ++i)
    cell_error[i] = std::sqrt(e.cell_H1_squared[i]);
  rec.diagnostics.error_integration_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  return cell_error;
}

/// The ZZ estimate of a P1 field on tetrahedra into `rec` (estimate, its
/// effectivity against the H¹ error when known, estimate_s); returns the
/// indicator per tetrahedron and, in `recovered`, the recovery behind it.
std::vector<double> record_estimate3(const VolumeMesh& mesh, const std::vector<double>& u,
                                     CycleRecord& rec, Recovered3* recovered = nullptr);

/// The residual estimate of a P1 field on tetrahedra and its L² version
/// into `rec`'s diagnostics beside the ZZ estimate `zz` (with the
/// effectivities when the H¹ error is known), and into `rec.estimate` when
/// `estimator` is "residual"; their time is added to estimate_s. Returns
/// the H¹ one.
ErrorEstimate record_residual3(const VolumeMesh& mesh, const std::vector<double>& u,
                               const Problem& problem, const std::string& estimator, double zz,
                               CycleRecord& rec, ErrorEstimate* l2 = nullptr);

/// The mean ratio and dihedral angles of a 3D cycle.
void record_quality3(const VolumeMesh& mesh, CycleRecord& rec);

/// cycle-K.mesh/.sol, cycle-K.vtu (with `fields` and the mean ratio) and
/// mesh-K.svg (the middle cut) as `output` asks, into `dir`.
void write_cycle_files3(const std::string& dir, int k, const VolumeMesh& mesh, const FeProblem3& fe,
                        std::map<std::string, std::vector<double>> fields,
                        const OutputOptions& output);

}  // namespace coadapt::detail
