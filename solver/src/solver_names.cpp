// The names of the solver types and outcomes, as problem files and reports
// spell them (part of coadapt_problem: the problem file needs them).
#include "coadapt/common/error.hpp"
#include "coadapt/solver/linear_solver.hpp"

namespace coadapt {

SolverType parse_solver_type(const std::string& name) {
  if (name == "amg-pcg") return SolverType::AmgPcg;
  if (name == "cg-jacobi") return SolverType::CgJacobi;
  if (name == "cg-ic") return SolverType::CgIc;
  if (name == "direct") return SolverType::Direct;
  throw InputError(
      detail::concat("unknown solver type '", name, "' (amg-pcg | cg-jacobi | cg-ic | direct)"));
}

std::string to_string(SolverType type) {
  switch (type) {
    case SolverType::AmgPcg:
      return "amg-pcg";
    case SolverType::CgJacobi:
      return "cg-jacobi";
    case SolverType::CgIc:
      return "cg-ic";
    case SolverType::Direct:
      return "direct";
  }
  return "unknown";
}

std::string to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::Converged:
      return "converged";
    case SolveStatus::NotConverged:
      return "not converged";
    case SolveStatus::Breakdown:
      return "breakdown";
  }
  return "unknown";
}

}  // namespace coadapt
