#pragma once
/// \file acvt.hpp
/// Anisotropic centroidal Voronoi tessellations (ACVT) and their dual
/// Delaunay triangulations (ACVDT) after Du & Wang: vertex optimisation of a
/// triangle mesh for a metric, by Lloyd iteration or L-BFGS on the same
/// energy.

#include <vector>

#include "coadapt/mesh/metric.hpp"

namespace coadapt {

enum class AcvtMethod { Lloyd, Lbfgs };

/// Options of the ACVT optimisation (Du & Wang).
struct AcvtOptions {
  AcvtMethod method = AcvtMethod::Lbfgs;
  int iterations = 8;  ///< optimisation iterations (≥ 0)
  /// Isotropic CVT as the special case: energy with M = I and density
  /// ρ = det M (= h⁻⁴ for M = h⁻² I, i.e. ρ = h^{−(d+2)}).
  bool isotropic = false;
  bool reconnect = true;  ///< anisotropic Delaunay flips after each iteration (ACVDT)
  /// The reconnection's flips Delaunay in this metric instead of the
  /// optimised one (null: the optimised one); e.g. K⁻¹ for meshes whose
  /// connectivity must stay K⁻¹-Delaunay (M-matrix) while the generators
  /// follow the error metric.
  const MetricField* connectivity = nullptr;
  int lbfgs_memory = 7;
  /// L-BFGS: the flips, and the metric sampled at the moved vertices,
  /// after every k-th step and after the last (Lloyd: after every sweep);
  /// the steps in between keep the regions of their line search's accepted
  /// trial (k = 2 reaches k = 1's energies for less time; docs/performance.md).
  int lbfgs_reconnect_every = 2;
};

/// What the optimisation did: the energy before the first and after
/// every iteration (`energy[0]` is the start), and the elapsed seconds.
struct AcvtReport {
  std::vector<double> energy;
  std::vector<double> seconds;
  long moves = 0, rejected_moves = 0, flips = 0;
};

/// Optimises the vertex positions of `mesh` as generators of an anisotropic
/// centroidal Voronoi tessellation of the metric, E = Σᵢ ∫_{Vᵢ} ρ (x−zᵢ)ᵀM(x)(x−zᵢ),
/// with Vᵢ approximated on the triangulation (each triangle clipped by the
/// metric bisectors of its vertices: the circumcentric dual where it is
/// non-obtuse; M constant per triangle, integrated exactly), and reconnection by metric
/// Delaunay flips (the ACVDT). Corners stay, boundary vertices move
/// along their segment, no triangle is ever inverted (exact orientation).
/// Each iteration is linear in the number of vertices.
AcvtReport optimize_acvt(Mesh& mesh, const MetricField& metric, const AcvtOptions& options = {});

}  // namespace coadapt
