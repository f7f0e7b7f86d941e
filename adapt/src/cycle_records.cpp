#include "cycle_records.hpp"

#include <filesystem>

#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/mesh_svg.hpp"
#include "coadapt/mesh/tetmesh.hpp"

namespace coadapt::detail {

std::vector<double> record_estimate3(const VolumeMesh& mesh, const std::vector<double>& u,
                                     CycleRecord& rec, Recovered3* recovered) {
  const auto t = std::chrono::steady_clock::now();
  const VolumeTopology topo(mesh);
  Recovered3 r = recover_derivatives3(topo, u);
  std::vector<double> indicator = zz_indicators3(topo, u, r.gradient);
  double s = 0;
  for (const double e : indicator) s += e * e;
  rec.estimate = std::sqrt(s);
  if (rec.error_H1 && *rec.error_H1 > 0) rec.effectivity = *rec.estimate / *rec.error_H1;
  rec.times.estimate_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  if (recovered) *recovered = std::move(r);
  return indicator;
}

ErrorEstimate record_residual3(const VolumeMesh& mesh, const std::vector<double>& u,
                               const Problem& problem, const std::string& estimator, double zz,
                               CycleRecord& rec, ErrorEstimate* l2) {
  const auto t = std::chrono::steady_clock::now();
  ErrorEstimate r = residual_estimate3(mesh, u, problem);
  ErrorEstimate r_l2 = residual_estimate_L2_3(mesh, r);
  auto& d = rec.diagnostics;
  d.estimate_residual = r.total;
  d.estimate_residual_L2 = r_l2.total;
  d.estimate_zz = zz;
  rec.estimate = estimator == "residual" ? r.total : zz;
  if (rec.error_H1 && *rec.error_H1 > 0) {
    d.effectivity_residual = r.total / *rec.error_H1;
    d.effectivity_zz = zz / *rec.error_H1;
    rec.effectivity = *rec.estimate / *rec.error_H1;
  }
  if (l2) *l2 = std::move(r_l2);
  rec.times.estimate_s +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  return r;
}

void record_quality3(const VolumeMesh& mesh, CycleRecord& rec) {
  const TetQuality q = tet_quality(mesh);
  rec.mesh_quality.quality_min = q.mean_ratio_min;
  rec.mesh_quality.quality_mean = q.mean_ratio_mean;
  rec.mesh_quality.max_angle_deg = q.dihedral_max;
  rec.mesh_quality.min_dihedral_deg = q.dihedral_min;
}

void write_cycle_files3(const std::string& dir_name, int k, const VolumeMesh& mesh,
                        const FeProblem3& fe, std::map<std::string, std::vector<double>> fields,
                        const OutputOptions& output) {
  namespace fs = std::filesystem;
  const fs::path dir(dir_name);
  const std::string stem = "cycle-" + std::to_string(k);
  write_medit_volume_mesh(mesh, (dir / (stem + ".mesh")).string());
  write_medit_sol({1, fe.vertex_values(), 3}, (dir / (stem + ".sol")).string());
  const std::vector<double> quality = tet_mean_ratios(mesh);
  if (output.vtu) {
    fields["mean_ratio"] = quality;
    fe.write_vtu((dir / (stem + ".vtu")).string(), fields);
  }
  if (output.plots) {
    // The 3D counterpart of the 2D mesh drawing: the cut by the middle
    // plane z = const, coloured by the mean ratio.
    const std::string svg = volume_cut_svg(mesh, quality);
    write_file_atomically((dir / ("mesh-" + std::to_string(k) + ".svg")).string(),
                          [&](std::ostream& o) { o << svg; });
  }
}

}  // namespace coadapt::detail
