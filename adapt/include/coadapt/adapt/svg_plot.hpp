#pragma once
/// \file svg_plot.hpp
/// Pictures of a study: convergence plots and mesh drawings as SVG.

#include <string>
#include <vector>

#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/mesh_svg.hpp"

namespace coadapt {

/// convergence.svg: errors against n_dofs on log–log axes with reference
/// slopes of the optimal rates for `degree`, and solver iterations per cycle.
std::string convergence_svg(const StudyReport& report, int degree);

/// work-precision.svg: the error (with an exact solution: in the norm of
/// `Adaptation/norm`, L² or else H¹; without one: the estimate) against cumulative total work (mesh
/// + assemble + solve + estimate seconds), co-adapted vs error-only; and cumulative solve time
/// against n_dofs.
std::string work_precision_svg(const StudyReport& coadapted, const StudyReport& error_only);

/// Writes `svg` to `path` (atomically) and, where `rsvg-convert` (Debian
/// librsvg2-bin) is installed, the same picture as PNG beside it (PATH.png
/// with .svg replaced; also atomic). Returns whether the PNG was written.
bool write_plot(const std::string& svg, const std::string& path);

}  // namespace coadapt
