// Distributed P1 solve, side by side at 1 and 2 ranks (or any list): the
// per-phase times (the slowest rank's) and every rank's peak memory, from
// 10^5 to 10^7 DoFs. The program starts itself under mpirun once per rank
// count and size, so each row is a fresh process, as a user runs it.
//
//   bench_distributed [--h 0.066] [--refinements 4,5,6,7] [--ranks 1,2]
//
// Worker mode (--worker, under mpirun) prints one JSON line on rank 0.
#include <mpi.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/solver/fe_problem.hpp"
#include "coadapt/solver/mpi.hpp"

using namespace coadapt;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::vector<int> parse_list(const std::string& s) {
  std::vector<int> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) out.push_back(std::stoi(item));
  return out;
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

// One size on the ranks of this mpirun: every rank builds the same mesh
// (the loop's meshes are replicated), then the distributed FE phases.
int worker(double h, int refinements) {
  auto t = Clock::now();
  Mesh mesh = triangulate(Domain::rectangle(0, 1, 0, 1), {h});
  for (int k = 0; k < refinements; ++k) mesh = refine_uniform(mesh);
  const double mesh_s = mpi_max(seconds_since(t));
  ProblemSpec spec;
  spec.rhs = "2*pi^2*sin(pi*x)*sin(pi*y)";
  spec.exact_solution = "sin(pi*x)*sin(pi*y)";
  spec.exact_gradient = "pi*cos(pi*x)*sin(pi*y); pi*sin(pi*x)*cos(pi*y)";
  const Problem problem(spec);
  LinearSolverOptions solver;
  solver.tolerance = 1e-8;

  MPI_Barrier(MPI_COMM_WORLD);
  t = Clock::now();
  FeProblem fe(mesh, problem, fe_options_for(1, solver));
  const double setup_s = mpi_max(seconds_since(t));
  t = Clock::now();
  fe.assemble();
  const double assemble_s = mpi_max(seconds_since(t));
  const SolveReport r = fe.solve(solver);
  t = Clock::now();
  const ErrorNorms e = fe.errors();
  const double errors_s = mpi_max(seconds_since(t));

  const double rss = peak_rss_mb();
  std::vector<double> rss_all(mpi_size(), rss);
  MPI_Gather(&rss, 1, MPI_DOUBLE, rss_all.data(), 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  if (mpi_rank() == 0) {
    nlohmann::json j;
    j["ranks"] = mpi_size();
    j["dofs"] = fe.n_dofs();
    j["triangles"] = mesh.n_triangles();
    j["mesh_s"] = mesh_s;
    j["fe_setup_s"] = setup_s;
    j["assemble_s"] = assemble_s;
    j["amg_setup_s"] = r.setup_s;
    j["solve_s"] = r.solve_s;
    j["errors_s"] = errors_s;
    j["iterations"] = r.iterations;
    j["converged"] = r.converged();
    j["error_H1"] = e.H1;
    j["dofs_per_rank"] = r.rows_per_rank;
    j["peak_rss_mb_per_rank"] = rss_all;
    std::printf("%s\n", j.dump().c_str());
  }
  return r.converged() ? 0 : 1;
}

// The worker's JSON line, or null when the run failed.
nlohmann::json run_worker(const char* self, int ranks, double h, int refinements) {
  const std::string cmd = std::string(COADAPT_MPIEXEC) + " -np " + std::to_string(ranks) + " " +
                          self + " --worker --h " + std::to_string(h) + " --refinements " +
                          std::to_string(refinements);
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  if (!pipe) return nullptr;
  std::string out;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe.get())) out += buffer;
  const auto start = out.rfind("{\"");
  if (start == std::string::npos) {
    std::fprintf(stderr, "'%s' printed no result:\n%s\n", cmd.c_str(), out.c_str());
    return nullptr;
  }
  return nlohmann::json::parse(out.substr(start), nullptr, false);
}

double work_s(const nlohmann::json& j) {
  return j["fe_setup_s"].get<double>() + j["assemble_s"].get<double>() +
         j["amg_setup_s"].get<double>() + j["solve_s"].get<double>();
}

double max_rss(const nlohmann::json& j) {
  double m = 0;
  for (const double v : j["peak_rss_mb_per_rank"]) m = std::max(m, v);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  double h = 0.066;
  std::vector<int> refinements{4, 5, 6, 7}, ranks{1, 2};
  bool is_worker = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--worker") {
      is_worker = true;
    } else if (a == "--h" && has_value) {
      h = std::stod(argv[++i]);
    } else if (a == "--refinements" && has_value) {
      refinements = parse_list(argv[++i]);
    } else if (a == "--ranks" && has_value) {
      ranks = parse_list(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: bench_distributed [--h H] [--refinements K,K,...] [--ranks R,R,...]\n");
      return 2;
    }
  }
  if (is_worker) {
    MpiSession mpi(argc, argv);
    return worker(h, refinements.empty() ? 0 : refinements.front());
  }

  std::printf(
      "P1 Poisson on the unit square, BoomerAMG-PCG to 1e-8; times in s (slowest rank),\n"
      "memory in MiB (largest rank). work = FE set-up (partition, triangulation, DoFs)\n"
      "+ assembly + AMG set-up + solve; errors = the L2/H1 integration.\n\n");
  std::printf("%10s %5s %8s %8s %8s %8s %8s %8s %5s %9s %9s %9s\n", "DoFs", "ranks", "fe_setup",
              "assemble", "amg_set", "solve", "work", "errors", "its", "rss_max", "speedup",
              "rss_ratio");
  int failures = 0;
  for (const int k : refinements) {
    nlohmann::json first;
    for (const int r : ranks) {
      const nlohmann::json j = run_worker(argv[0], r, h, k);
      if (j.is_null() || j.is_discarded() || !j["converged"].get<bool>()) {
        std::printf("%10s %5d  failed\n", "?", r);
        ++failures;
        continue;
      }
      if (first.is_null()) first = j;
      std::printf("%10d %5d %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %5d %9.0f %9.2f %9.2f\n",
                  j["dofs"].get<int>(), r, j["fe_setup_s"].get<double>(),
                  j["assemble_s"].get<double>(), j["amg_setup_s"].get<double>(),
                  j["solve_s"].get<double>(), work_s(j), j["errors_s"].get<double>(),
                  j["iterations"].get<int>(), max_rss(j), work_s(first) / work_s(j),
                  max_rss(j) / max_rss(first));
      std::fflush(stdout);
    }
  }
  return failures == 0 ? 0 : 1;
}
