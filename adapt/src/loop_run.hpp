#pragma once
// A loop run a cycle at a time, behind AdaptiveRun: the 2D loop
// (adaptive_loop.cpp) and the 3D one (adaptive_loop3.cpp). Private to
// coadapt::adapt.

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coadapt/adapt/convergence_table.hpp"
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

/// The loop on tetrahedra (P1). \throws InputError for P2.
std::unique_ptr<LoopRun> make_loop3(const ProblemFile& file, const StudyOptions& options);

}  // namespace coadapt::detail
