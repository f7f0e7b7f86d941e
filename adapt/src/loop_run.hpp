#pragma once
// A loop run a cycle at a time, behind AdaptiveRun: the 2D loop
// (adaptive_loop.cpp) and the 3D one (adaptive_loop3.cpp). Private to
// coadapt::adapt.

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/adapt/policy.hpp"
#include "coadapt/adapt/study.hpp"
#include "coadapt/solver/parameters.hpp"

namespace coadapt::detail {

struct LoopRun {
  virtual ~LoopRun() = default;
  virtual bool done() const = 0;
  virtual void step() = 0;
  virtual StudyReport finish() = 0;
};

/// "lo, hi" of Problem/solution bounds, or none. \throws InputError when malformed.
std::optional<std::array<double, 2>> parse_bounds(const std::string& text);
/// Values outside [lo, hi] beyond round-off (1e-9 of the range, at least 1e-9).
int count_bound_violations(const std::vector<double>& values, const std::array<double, 2>& bounds);

/// The policy's view of a cycle's solve: its iterations and factor, and for
/// a balanced stop short of Solver/tolerance (`tolerance`) the iterations
/// the full solve would have taken, extrapolated at the last iterations'
/// rate (recorded in rec's iterations_to_tolerance), with the factor that
/// count implies.
SolverObservation observe_solve(CycleRecord& rec, double tolerance);

/// A balanced stop solved on: `more`'s iterations added to rec's, its end
/// state taken.
void add_solve_on(CycleRecord& rec, const SolveReport& more);

/// The prices of shape steps in `obs`: `model_error(a_cap, alignment)` is the
/// continuous model's error of the next metric's shape at equal complexity;
/// the ratios are against the current shape (a_now, alignment_now), whose
/// error is computed once, on the first price asked.
void set_shape_prices(SolverObservation& obs,
                      std::function<double(double a_cap, double alignment)> model_error,
                      double a_now, double alignment_now);

/// The policy's decision into rec, timed as the co-adapted loop's work
/// (estimate_s and total_s: the prices are model errors of candidate
/// metrics); without feedback, "feedback off: keep".
void decide(CoadaptationPolicy& policy, const SolverObservation& obs, bool feedback,
            CycleRecord& rec);

/// The loop on tetrahedra (P1). \throws InputError for P2.
std::unique_ptr<LoopRun> make_loop3(const ProblemFile& file, const StudyOptions& options);

}  // namespace coadapt::detail
