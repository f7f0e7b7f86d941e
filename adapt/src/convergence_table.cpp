#include "coadapt/adapt/convergence_table.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/solver/mpi.hpp"

namespace coadapt {

double convergence_rate(const std::vector<double>& n, const std::vector<double>& error) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (std::size_t i = 0; i < n.size() && i < error.size(); ++i) {
    if (!(n[i] > 0 && error[i] > 0 && std::isfinite(n[i]) && std::isfinite(error[i]))) continue;
    const double x = std::log(n[i]), y = std::log(error[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    ++m;
  }
  if (m < 2) return NAN;
  const double den = m * sxx - sx * sx;
  return den != 0 ? (m * sxy - sx * sy) / den : NAN;
}

namespace {

std::optional<double> column(const CycleRecord& c, const std::string& name) {
  if (name == "error_L2") return c.error_L2;
  if (name == "error_H1") return c.error_H1;
  if (name == "error_energy") return c.error_energy;
  COADAPT_VERIFY(false, "unknown column ", name);
  return std::nullopt;
}

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
std::string fmt(const char* f, const std::optional<double>& v) { return v ? fmt(f, *v) : "-"; }

/// Rate between consecutive cycles k−1 and k.
double local_rate(const StudyReport& r, std::size_t k, const std::string& name) {
  if (k == 0) return NAN;
  const auto a = column(r.cycles[k - 1], name), b = column(r.cycles[k], name);
  if (!a || !b) return NAN;
  return convergence_rate({double(r.cycles[k - 1].n_dofs), double(r.cycles[k].n_dofs)}, {*a, *b});
}

nlohmann::json opt(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return *v;
}
nlohmann::json num(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

/// report.json's `coadaptation` object: the decision, the loop's
/// diagnostics, then the policy's numbers (where both name a value, the
/// policy's is the one it judged).
nlohmann::json coadaptation_json(const CycleRecord& c) {
  nlohmann::json co = nlohmann::json::object();
  co["decision"] = c.decision;
  for (const auto& [name, member] : diagnostics_fields())
    if (const auto& v = c.diagnostics.*member) co[name] = num(*v);
  if (c.policy)
    for (const auto& [name, member] : policy_fields())
      if (const auto& v = (*c.policy).*member) co[name] = num(*v);
  return co;
}

}  // namespace

double study_rate(const StudyReport& report, const std::string& name, int first) {
  const int n = static_cast<int>(report.cycles.size());
  if (first < 0) first = std::max(0, n + first);
  std::vector<double> x, y;
  for (int k = first; k < n; ++k) {
    const auto v = column(report.cycles[k], name);
    if (!v) continue;
    x.push_back(report.cycles[k].n_dofs);
    y.push_back(*v);
  }
  return convergence_rate(x, y);
}

namespace {

/// True when some cycle's energy-norm error is not its H1 error (K ≠ I):
/// only then do the tables carry it.
bool energy_differs(const StudyReport& r) {
  for (const auto& c : r.cycles)
    if (c.error_energy && c.error_H1 &&
        std::abs(*c.error_energy - *c.error_H1) > 1e-9 * *c.error_H1)
      return true;
  return false;
}

}  // namespace

std::string to_markdown(const StudyReport& r) {
  std::ostringstream out;
  const bool energy = energy_differs(r);
  out << "| cycle | vertices | cells | dofs | L2 error | rate | H1 error | rate | "
      << (energy ? "energy error | rate | " : "")
      << "estimate | effectivity | solver | its | conv. factor | rel. residual | setup s | solve s "
         "| "
         "total s |\n";
  out << "|---:|---:|---:|---:|---:|---:|---:|---:|" << (energy ? "---:|---:|" : "")
      << "---:|---:|:---|---:|---:|---:|---:|---:|---:|\n";
  for (std::size_t k = 0; k < r.cycles.size(); ++k) {
    const auto& c = r.cycles[k];
    out << "| " << c.cycle << " | " << c.n_vertices << " | " << c.n_cells << " | " << c.n_dofs
        << " | " << fmt("%.3e", c.error_L2) << " | " << fmt("%.2f", local_rate(r, k, "error_L2"))
        << " | " << fmt("%.3e", c.error_H1) << " | " << fmt("%.2f", local_rate(r, k, "error_H1"));
    if (energy)
      out << " | " << fmt("%.3e", c.error_energy) << " | "
          << fmt("%.2f", local_rate(r, k, "error_energy"));
    out << " | " << fmt("%.3e", c.estimate) << " | " << fmt("%.2f", c.effectivity) << " | "
        << to_string(c.solver.type)
        << (c.solver.converged() ? "" : " (" + to_string(c.solver.status) + ")") << " | "
        << c.solver.iterations << " | " << fmt("%.3f", c.solver.convergence_factor) << " | "
        << fmt("%.1e", c.solver.relative_residual) << " | " << fmt("%.3f", c.solver.setup_s)
        << " | " << fmt("%.3f", c.solver.solve_s) << " | " << fmt("%.3f", c.times.total_s)
        << " |\n";
  }
  out << "\nrates (least-squares slope vs n_dofs, all cycles): L2 "
      << fmt("%.3f", study_rate(r, "error_L2")) << ", H1 "
      << fmt("%.3f", study_rate(r, "error_H1"));
  if (energy) out << ", energy " << fmt("%.3f", study_rate(r, "error_energy"));
  // An adaptive study: cycle 0 is the initial mesh, the others are adapted.
  if (r.command != "solve" && r.cycles.size() >= 3)
    out << "; from cycle 1 (the adapted meshes): L2 " << fmt("%.3f", study_rate(r, "error_L2", 1))
        << ", H1 " << fmt("%.3f", study_rate(r, "error_H1", 1))
        << (energy ? ", energy " + fmt("%.3f", study_rate(r, "error_energy", 1)) : std::string());
  out << "\n";
  bool decisions = false;
  for (const auto& c : r.cycles)
    decisions = decisions || (!c.decision.empty() && c.decision != "error-only");
  if (decisions) {
    out << "\nco-adaptation decisions (after each cycle, for the next):\n";
    for (const auto& c : r.cycles) out << "- cycle " << c.cycle << ": " << c.decision << "\n";
  }
  return out.str();
}

namespace {

/// Per cycle, the error in the adaptation norm, or the estimate without an
/// exact solution; and which it is.
std::pair<std::vector<double>, std::string> adaptation_errors(const StudyReport& r,
                                                              const std::string& norm) {
  std::vector<double> e;
  const bool exact = !r.cycles.empty() && r.cycles.back().error_L2.has_value();
  for (const auto& c : r.cycles) {
    const auto& v = !exact ? c.estimate : norm == "H1" ? c.error_H1 : c.error_L2;
    e.push_back(v ? *v : NAN);
  }
  return {e, exact ? (norm == "H1" ? "H1" : "L2") : "estimate"};
}

/// The cumulative cost at which `errors` first reach `target` from cycle 1
/// on, log–log interpolated between cycles.
std::optional<double> cost_to(const std::vector<double>& errors, const std::vector<double>& costs,
                              double target) {
  for (std::size_t k = 1; k < errors.size(); ++k) {
    if (!(errors[k] <= target)) continue;
    const double e0 = errors[k - 1], e1 = errors[k];
    if (e0 <= target || e0 == e1) return costs[k];
    const double w = (std::log(e0) - std::log(target)) / (std::log(e0) - std::log(e1));
    return std::exp((1 - w) * std::log(costs[k - 1]) + w * std::log(costs[k]));
  }
  return std::nullopt;
}

std::vector<double> cumulative(const StudyReport& r, double CycleTimes::*phase) {
  std::vector<double> out;
  double t = 0;
  for (const auto& c : r.cycles) out.push_back(t += c.times.*phase);
  return out;
}

}  // namespace

StudyFailure study_failure(const StudyReport& report) {
  for (const auto& c : report.cycles) {
    if (!c.solver.converged()) {
      char buf[256];
      std::snprintf(
          buf, sizeof buf,
          "the linear solver (%s) did not converge in cycle %d: %s after %d iterations, relative "
          "residual %.3g",
          to_string(c.solver.type).c_str(), c.cycle, to_string(c.solver.status).c_str(),
          c.solver.iterations, c.solver.relative_residual);
      return {2, buf};
    }
    if (!c.remesh_message.empty())
      return {2, detail::concat("the remesher did not reach the metric in cycle ", c.cycle, ": ",
                                c.remesh_message)};
  }
  return {};
}

Comparison compare_at_equal_error(const StudyReport& co, const StudyReport& eo,
                                  const std::string& norm) {
  Comparison c;
  const auto [ec, name] = adaptation_errors(co, norm);
  const auto ee = adaptation_errors(eo, norm).first;
  c.norm = name;
  if (ec.empty() || ee.empty()) return c;
  const double target = std::max(ec.back(), ee.back());
  for (auto [phase, ratio] : {std::pair{&CycleTimes::total_s, &c.total_time_ratio},
                              std::pair{&CycleTimes::solve_s, &c.solve_time_ratio}}) {
    const auto tc = cost_to(ec, cumulative(co, phase), target),
               te = cost_to(ee, cumulative(eo, phase), target);
    if (tc && te && *tc > 0) *ratio = *te / *tc;
  }
  return c;
}

std::string comparison_markdown(const StudyReport& co, const StudyReport& eo) {
  std::ostringstream out;
  if (co.comparison) {
    const Comparison& c = *co.comparison;
    out << "baseline: the error-only loop with " << (c.warm_start ? "warm start" : "cold start")
        << " and "
        << (c.stopping == "balanced" ? "balanced stopping" : "solves to Solver/tolerance")
        << (c.stopping == "balanced"
                ? " (fair: the same solver practice; only the mesh-shape and AMG feedback differ)"
                : " (naive: Co-adaptation/baseline = naive)")
        << "\nat equal error (" << c.norm << "): error-only / co-adapted cumulative total time "
        << fmt("%.2f", c.total_time_ratio) << "x, solve time " << fmt("%.2f", c.solve_time_ratio)
        << "x\n\n";
  }
  const bool energy = energy_differs(co) || energy_differs(eo);
  out << "| cycle | vertices (co / err) | L2 error (co / err) | H1 error (co / err) | "
      << (energy ? "energy error (co / err) | " : "")
      << "AMG its (co / err) | "
         "CG-Jacobi its (co / err) | M-matrix violations (co / err) | cum. solve s (co / err) | "
         "cum. total s (co / err) |\n";
  out << "|---:|---:|---:|---:|" << (energy ? "---:|" : "") << "---:|---:|---:|---:|---:|\n";
  double cs = 0, es = 0, ct = 0, et = 0;
  const std::size_t n = std::min(co.cycles.size(), eo.cycles.size());
  for (std::size_t k = 0; k < n; ++k) {
    const auto& a = co.cycles[k];
    const auto& b = eo.cycles[k];
    cs += a.times.solve_s;
    es += b.times.solve_s;
    ct += a.times.total_s;
    et += b.times.total_s;
    out << "| " << a.cycle << " | " << a.n_vertices << " / " << b.n_vertices << " | "
        << fmt("%.3e", a.error_L2) << " / " << fmt("%.3e", b.error_L2) << " | "
        << fmt("%.3e", a.error_H1) << " / " << fmt("%.3e", b.error_H1);
    if (energy) out << " | " << fmt("%.3e", a.error_energy) << " / " << fmt("%.3e", b.error_energy);
    out << " | " << a.solver.iterations << " / " << b.solver.iterations << " | "
        << fmt("%.0f", a.diagnostics.cg_jacobi_iterations) << " / "
        << fmt("%.0f", b.diagnostics.cg_jacobi_iterations) << " | "
        << fmt("%.0f", a.diagnostics.positive_offdiagonal) << " / "
        << fmt("%.0f", b.diagnostics.positive_offdiagonal) << " | " << fmt("%.3f", cs) << " / "
        << fmt("%.3f", es) << " | " << fmt("%.3f", ct) << " / " << fmt("%.3f", et) << " |\n";
  }
  if (n > 0) {
    const auto& a = co.cycles[n - 1];
    const auto& b = eo.cycles[n - 1];
    out << "\nfinal cycle: cumulative solve time error-only / co-adapted = " << fmt("%.2f", es / cs)
        << "x, cumulative total time = " << fmt("%.2f", et / ct) << "x";
    if (a.error_L2 && b.error_L2)
      out << "; error co-adapted / error-only: L2 " << fmt("%.3f", *a.error_L2 / *b.error_L2)
          << ", H1 " << fmt("%.3f", *a.error_H1 / *b.error_H1)
          << (energy && a.error_energy && b.error_energy
                  ? ", energy " + fmt("%.3f", *a.error_energy / *b.error_energy)
                  : std::string());
    else if (a.estimate && b.estimate) {
      out << "; estimate co-adapted / error-only " << fmt("%.3f", *a.estimate / *b.estimate);
      // Without an exact solution the estimators can disagree (a smoothed
      // gradient misses the oscillations of a solution that violates the
      // maximum principle, a residual does not): the others beside it.
      const auto ea = a.diagnostics.estimate_zz_energy, eb = b.diagnostics.estimate_zz_energy;
      const auto ra = a.diagnostics.estimate_residual, rb = b.diagnostics.estimate_residual;
      if (ea && eb && *eb > 0) out << " (energy-norm ZZ " << fmt("%.3f", *ea / *eb);
      if (ra && rb && *rb > 0)
        out << (ea && eb && *eb > 0 ? ", " : " (") << "residual " << fmt("%.3f", *ra / *rb);
      if ((ea && eb && *eb > 0) || (ra && rb && *rb > 0)) out << ")";
    }
    const auto va = a.diagnostics.bound_violations, vb = b.diagnostics.bound_violations;
    if (va && vb) out << "; vertices outside the solution bounds: " << *va << " / " << *vb;
    out << "\n";
  }
  return out.str();
}

std::string to_csv(const StudyReport& r) {
  std::ostringstream out;
  out.precision(10);
  out << "cycle,n_vertices,n_cells,n_dofs,error_L2,error_H1,error_energy,estimate,effectivity,"
         "solver,"
         "iterations,converged,relative_residual,convergence_factor,setup_s,solve_s,"
         "quality_min,quality_mean,anisotropy_max,max_angle_deg,mesh_s,assemble_s,"
         "estimate_s,total_s,decision\n";
  auto o = [](const std::optional<double>& v) {
    if (!v || !std::isfinite(*v)) return std::string();
    std::ostringstream s;
    s.precision(10);
    s << *v;
    return s.str();
  };
  for (const auto& c : r.cycles) {
    out << c.cycle << ',' << c.n_vertices << ',' << c.n_cells << ',' << c.n_dofs << ','
        << o(c.error_L2) << ',' << o(c.error_H1) << ',' << o(c.error_energy) << ',' << o(c.estimate)
        << ',' << o(c.effectivity) << ',' << to_string(c.solver.type) << ',' << c.solver.iterations
        << ',' << (c.solver.converged() ? "true" : "false") << ',' << c.solver.relative_residual
        << ',' << c.solver.convergence_factor << ',' << c.solver.setup_s << ',' << c.solver.solve_s
        << ',' << c.mesh_quality.quality_min << ',' << c.mesh_quality.quality_mean << ','
        << c.mesh_quality.anisotropy_max << ',' << c.mesh_quality.max_angle_deg << ','
        << c.times.mesh_s << ',' << c.times.assemble_s << ',' << c.times.estimate_s << ','
        << c.times.total_s << ",\"" << c.decision << "\"\n";
  }
  return out.str();
}

std::string to_json(const StudyReport& r, const std::string& version) {
  using nlohmann::json;
  json doc;
  doc["coadapt_version"] = version;
  doc["command"] = r.command;
  doc["problem"] = r.problem;
  doc["dimension"] = r.dimension;
  doc["mpi_ranks"] = mpi_size();
  json params = json::object();
  for (const auto& [k, v] : r.parameters) params[k] = v;
  doc["parameters"] = params;
  json cycles = json::array();
  for (const auto& c : r.cycles) {
    json j;
    j["cycle"] = c.cycle;
    j["n_vertices"] = c.n_vertices;
    j["n_cells"] = c.n_cells;
    j["n_dofs"] = c.n_dofs;
    j["error_L2"] = opt(c.error_L2);
    j["error_H1"] = opt(c.error_H1);
    j["error_energy"] = opt(c.error_energy);
    j["estimate"] = opt(c.estimate);
    j["effectivity"] = opt(c.effectivity);
    json s;
    s["type"] = to_string(c.solver.type);
    s["status"] = to_string(c.solver.status);
    s["iterations"] = c.solver.iterations;
    s["converged"] = c.solver.converged();
    s["relative_residual"] = num(c.solver.relative_residual);
    s["convergence_factor"] = num(c.solver.convergence_factor);
    // Balanced stopping (co-adapted AMG-PCG): which criterion ended the
    // iterations, and the estimated algebraic error ‖x* − x‖_A.
    s["stopped_on"] = c.solver.stopped_on_energy ? "energy" : "tolerance";
    s["energy_error_estimate"] =
        c.solver.energy_error_estimate >= 0 ? json(c.solver.energy_error_estimate) : json();
    s["setup_s"] = c.solver.setup_s;
    s["solve_s"] = c.solver.solve_s;
    json sp = json::object();
    for (const auto& [k, v] : c.solver.parameters) sp[k] = v;
    s["parameters"] = sp;
    j["solver"] = s;
    // The solve's row blocks; assembly and estimation are still replicated
    // on every rank, which the memory per rank shows.
    j["dofs_per_rank"] = c.solver.rows_per_rank;
    j["peak_rss_mb_per_rank"] = c.solver.peak_rss_mb_per_rank;
    j["mesh_quality"] = {{"quality_min", num(c.mesh_quality.quality_min)},
                         {"quality_mean", num(c.mesh_quality.quality_mean)},
                         {"unit_edge_fraction", opt(c.mesh_quality.unit_edge_fraction)},
                         {"alignment_max", opt(c.mesh_quality.alignment_max)},
                         {"alignment_l2", opt(c.mesh_quality.alignment_l2)},
                         {"equidistribution_max", opt(c.mesh_quality.equidistribution_max)},
                         {"equidistribution_l2", opt(c.mesh_quality.equidistribution_l2)},
                         {"anisotropy_max", num(c.mesh_quality.anisotropy_max)},
                         {"max_angle_deg", num(c.mesh_quality.max_angle_deg)}};
    if (c.mesh_quality.min_dihedral_deg)
      j["mesh_quality"]["min_dihedral_deg"] = *c.mesh_quality.min_dihedral_deg;
    j["times"] = {{"mesh_s", c.times.mesh_s},
                  {"assemble_s", c.times.assemble_s},
                  {"solve_s", c.times.solve_s},
                  {"estimate_s", c.times.estimate_s},
                  {"total_s", c.times.total_s}};
    j["coadaptation"] = coadaptation_json(c);
    if (!c.remesh_message.empty())
      j["remesher"] = {{"status", "degraded"}, {"message", c.remesh_message}};
    cycles.push_back(j);
  }
  doc["cycles"] = cycles;
  if (r.comparison) {
    const Comparison& c = *r.comparison;
    doc["comparison"] = {{"baseline", {{"warm_start", c.warm_start}, {"stopping", c.stopping}}},
                         {"equal_error",
                          {{"total_time_ratio", opt(c.total_time_ratio)},
                           {"solve_time_ratio", opt(c.solve_time_ratio)},
                           {"norm", c.norm}}}};
  }
  doc["rates"] = {{"error_L2", num(study_rate(r, "error_L2"))},
                  {"error_H1", num(study_rate(r, "error_H1"))},
                  {"error_energy", num(study_rate(r, "error_energy"))}};
  if (r.command != "solve" && r.cycles.size() >= 3)
    doc["rates_adapted"] = {{"error_L2", num(study_rate(r, "error_L2", 1))},
                            {"error_H1", num(study_rate(r, "error_H1", 1))},
                            {"error_energy", num(study_rate(r, "error_energy", 1))}};
  return doc.dump(2) + "\n";
}

void write_report_files(const StudyReport& report, const std::string& dir,
                        const std::string& json_copy) {
  namespace fs = std::filesystem;
  const std::string md = to_markdown(report), csv = to_csv(report);
  const std::string json = to_json(report, COADAPT_VERSION);
  write_file_atomically((fs::path(dir) / "table.md").string(), [&](std::ostream& o) { o << md; });
  write_file_atomically((fs::path(dir) / "table.csv").string(), [&](std::ostream& o) { o << csv; });
  write_file_atomically((fs::path(dir) / "report.json").string(),
                        [&](std::ostream& o) { o << json; });
  if (!json_copy.empty()) write_file_atomically(json_copy, [&](std::ostream& o) { o << json; });
}

}  // namespace coadapt
