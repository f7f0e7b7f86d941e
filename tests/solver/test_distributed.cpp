// Run with 2 or 3 MPI ranks: the distributed system (METIS cells, each rank
// assembling its own rows into Hypre) equals the serial one, its partition
// is consistent, and its solve gives the serial solution and errors; the
// estimators split over the ranks give the serial estimates bitwise.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include "coadapt/adapt/adaptive_loop.hpp"
#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/adapt/error_metric.hpp"
#include "coadapt/adapt/estimators.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/solver/fe_problem.hpp"
#include "coadapt/solver/mpi.hpp"
#include "coadapt/solver/parameters.hpp"
#include "test_util.hpp"

using namespace coadapt;

namespace {

// Anisotropic, varying K, a reaction term, Dirichlet (inhomogeneous) and
// Neumann sides: every kind of row the assembly writes.
Problem test_problem() {
  ProblemSpec s;
  s.diffusion = "1 + x^2; 0.3*x*y; 1 + y^2";
  s.reaction = "0.5";
  s.rhs = "1 + x*y";
  s.exact_solution = "sin(2*x) * cos(y) + x*y";
  s.exact_gradient = "2*cos(2*x)*cos(y) + y; -sin(2*x)*sin(y) + x";
  s.neumann_markers = "2";
  s.neumann_value = "x - y";
  return Problem(s);
}

Mesh test_mesh() { return refine_uniform(triangulate(Domain::lshape(), {0.06})); }

double max_all(double v) {
  double out = v;
  MPI_Allreduce(&v, &out, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return out;
}
int sum_all(int v) {
  int out = v;
  MPI_Allreduce(&v, &out, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  return out;
}

// node → DoF of one system, inverted.
std::vector<int> invert(const std::vector<int>& node_dofs) {
  std::vector<int> node_of(node_dofs.size(), -1);
  for (std::size_t k = 0; k < node_dofs.size(); ++k) node_of[node_dofs[k]] = static_cast<int>(k);
  return node_of;
}

class Distributed : public ::testing::TestWithParam<int> {};

// The test problem assembled twice on the test mesh: alone on each rank,
// and split over the ranks.
struct SerialAndDistributed {
  explicit SerialAndDistributed(int degree)
      : serial(mesh, problem, {degree, false}), dist(mesh, problem, {degree, true}) {
    serial.assemble();
    dist.assemble();
  }
  const Problem problem = test_problem();
  const Mesh mesh = test_mesh();
  FeProblem serial, dist;
};

}  // namespace

TEST(Distributed, RunsOnSeveralRanks) {
  ASSERT_GE(mpi_size(), 2) << "run this test under mpirun -np 2 (or 3)";
}

// A x with the rows assembled rank by rank and multiplied by Hypre equals the
// serial matrix's product to 1e-12, and so do the right-hand sides and the
// M-matrix counts the policy reads.
TEST_P(Distributed, MatrixTimesRandomVectorEqualsSerial) {
  SerialAndDistributed both(GetParam());
  FeProblem &serial = both.serial, &dist = both.dist;
  ASSERT_FALSE(serial.is_distributed());
  ASSERT_TRUE(dist.is_distributed());
  ASSERT_EQ(serial.n_dofs(), dist.n_dofs());
  const auto serial_dofs = serial.node_dofs();
  const auto dist_node = invert(dist.node_dofs());

  std::mt19937 rng(17);  // the same vector on every rank
  std::uniform_real_distribution<double> uniform(-1, 1);
  std::vector<double> z(serial_dofs.size());
  for (double& v : z) v = uniform(rng);
  std::vector<double> xs(serial.n_dofs()), ys;
  for (std::size_t k = 0; k < z.size(); ++k) xs[serial_dofs[k]] = z[k];
  serial.matrix().multiply(xs, ys);

  const CsrRowBlock& block = dist.matrix_rows();
  EXPECT_EQ(block.n_global, serial.n_dofs());
  EXPECT_GT(block.rows.n_rows, 0);
  std::vector<double> xd(block.rows.n_rows), yd;
  for (int i = 0; i < block.rows.n_rows; ++i) xd[i] = z[dist_node[block.first_row + i]];
  multiply_distributed(block, xd, yd);
  double scale = 0, diff = 0, rhs_scale = 0, rhs_diff = 0;
  for (const double v : ys) scale = std::max(scale, std::abs(v));
  for (const double v : serial.rhs()) rhs_scale = std::max(rhs_scale, std::abs(v));
  for (int i = 0; i < block.rows.n_rows; ++i) {
    const int serial_row = serial_dofs[dist_node[block.first_row + i]];
    diff = std::max(diff, std::abs(yd[i] - ys[serial_row]));
    rhs_diff = std::max(rhs_diff, std::abs(dist.rhs()[i] - serial.rhs()[serial_row]));
  }
  EXPECT_GT(scale, 1);
  EXPECT_LT(max_all(diff), 1e-12 * scale);
  EXPECT_LT(max_all(rhs_diff), 1e-12 * rhs_scale);
  EXPECT_EQ(sum_all(block.rows.n_rows), serial.n_dofs());

  CsrRowBlock whole;
  whole.n_global = serial.n_dofs();
  whole.rows = serial.matrix();
  const OffDiagonalCount s = count_positive_offdiagonal(whole);
  const OffDiagonalCount d = count_positive_offdiagonal(block);
  EXPECT_GT(s.entries, 0);  // K's off-diagonal term gives positive couplings
  EXPECT_EQ(d.entries, s.entries);
  EXPECT_EQ(d.rows, s.rows);
}

// Every cell belongs to one rank, the same on every rank; each rank's rows
// are one contiguous block in rank order; a DoF belongs to the lowest rank
// among its cells', so every ghost a rank's cells touch is owned by a rank
// with a cell there; METIS balances the cells.
TEST_P(Distributed, PartitionIsConsistent) {
  const int degree = GetParam();
  const int size = mpi_size(), rank = mpi_rank();
  const Problem problem = test_problem();
  const Mesh mesh = test_mesh();
  FeProblem fe(mesh, problem, {degree, true});
  fe.assemble();
  const std::vector<int> owner = fe.cell_owners();
  ASSERT_EQ(static_cast<int>(owner.size()), mesh.n_triangles());
  std::vector<int> lo(owner), hi(owner);
  MPI_Allreduce(MPI_IN_PLACE, lo.data(), static_cast<int>(lo.size()), MPI_INT, MPI_MIN,
                MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, hi.data(), static_cast<int>(hi.size()), MPI_INT, MPI_MAX,
                MPI_COMM_WORLD);
  EXPECT_EQ(lo, owner);
  EXPECT_EQ(hi, owner);
  std::vector<int> cells_of(size, 0);
  for (const int r : owner) {
    ASSERT_GE(r, 0);
    ASSERT_LT(r, size);
    cells_of[r]++;
  }
  for (int r = 0; r < size; ++r)
    EXPECT_LT(std::abs(cells_of[r] - mesh.n_triangles() / double(size)),
              0.05 * mesh.n_triangles() / size)
        << "rank " << r;

  const CsrRowBlock& block = fe.matrix_rows();
  std::vector<int> first(size), count(size);
  MPI_Allgather(&block.first_row, 1, MPI_INT, first.data(), 1, MPI_INT, MPI_COMM_WORLD);
  MPI_Allgather(&block.rows.n_rows, 1, MPI_INT, count.data(), 1, MPI_INT, MPI_COMM_WORLD);
  EXPECT_EQ(first[0], 0);
  for (int r = 1; r < size; ++r) EXPECT_EQ(first[r], first[r - 1] + count[r - 1]);
  EXPECT_EQ(first[size - 1] + count[size - 1], fe.n_dofs());
  const auto rank_of_dof = [&](int dof) {
    return static_cast<int>(std::upper_bound(first.begin(), first.end(), dof) - first.begin()) - 1;
  };

  // The vertices: the lowest rank among their triangles'.
  const auto node_dofs = fe.node_dofs();
  std::vector<int> lowest(mesh.n_vertices(), size);
  for (int t = 0; t < mesh.n_triangles(); ++t)
    for (const int v : mesh.triangles[t]) lowest[v] = std::min(lowest[v], owner[t]);
  std::vector<int> highest(mesh.n_vertices(), -1);
  for (int t = 0; t < mesh.n_triangles(); ++t)
    for (const int v : mesh.triangles[t]) highest[v] = std::max(highest[v], owner[t]);
  int ghosts = 0, interface = 0;
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    ASSERT_EQ(rank_of_dof(node_dofs[v]), lowest[v]) << "vertex " << v;
    bool mine = false;
    for (int t = 0; t < mesh.n_triangles() && !mine; ++t)
      mine = owner[t] == rank && std::count(mesh.triangles[t].begin(), mesh.triangles[t].end(), v);
    if (mine && lowest[v] != rank) ++ghosts;
    if (mine && lowest[v] != highest[v]) ++interface;
  }
  // Every part of the connected domain meets another; the ranks' ghosts
  // are the interface vertices a lower rank owns.
  EXPECT_GT(interface, 0);
  EXPECT_GT(sum_all(ghosts), 0);
  // A rank's rows are the DoFs of its own cells.
  for (int i = 0; i < block.rows.n_rows; ++i) {
    const int row = block.first_row + i;
    bool coupled_to_self = false;
    for (int k = block.rows.row_ptr[i]; k < block.rows.row_ptr[i + 1]; ++k)
      coupled_to_self = coupled_to_self || block.rows.col_idx[k] == row;
    ASSERT_TRUE(coupled_to_self) << "row " << row << " has no diagonal";
  }
}

// The distributed solve (AMG-PCG to 1e-13) gives the serial solution and the
// serial errors to 1e-10; CG with Jacobi scaling, the loop's diagnostic,
// takes about as many iterations as Eigen's on the whole matrix.
TEST_P(Distributed, SolveAndErrorsEqualSerial) {
  SerialAndDistributed both(GetParam());
  FeProblem &serial = both.serial, &dist = both.dist;
  LinearSolverOptions o;
  o.tolerance = 1e-13;
  o.distributed = false;
  ASSERT_TRUE(serial.solve(o).converged());
  o.distributed = true;
  const SolveReport r = dist.solve(o);
  ASSERT_TRUE(r.converged());
  EXPECT_LT(r.relative_residual, 1e-13);
  ASSERT_EQ(static_cast<int>(r.rows_per_rank.size()), mpi_size());
  EXPECT_EQ(r.rows_per_rank[mpi_rank()], dist.matrix_rows().rows.n_rows);
  ASSERT_EQ(static_cast<int>(r.peak_rss_mb_per_rank.size()), mpi_size());

  const auto us = serial.nodal_field(), ud = dist.nodal_field();
  double diff = 0, norm = 0;
  for (std::size_t v = 0; v < us.vertex_values.size(); ++v) {
    diff = std::max(diff, std::abs(us.vertex_values[v] - ud.vertex_values[v]));
    norm = std::max(norm, std::abs(us.vertex_values[v]));
  }
  for (std::size_t e = 0; e < us.edge_values.size(); ++e)
    diff = std::max(diff, std::abs(us.edge_values[e] - ud.edge_values[e]));
  EXPECT_GT(norm, 0.5);
  EXPECT_LT(diff, 1e-10 * norm);
  const ErrorNorms es = serial.errors(), ed = dist.errors();
  EXPECT_NEAR(ed.L2, es.L2, 1e-10 * es.L2);
  EXPECT_NEAR(ed.H1, es.H1, 1e-10 * es.H1);
  EXPECT_NEAR(ed.energy, es.energy, 1e-10 * es.energy);

  LinearSolverOptions cg;
  cg.type = SolverType::CgJacobi;
  cg.tolerance = 1e-8;
  cg.max_iterations = 5000;
  std::vector<double> xs, xd;
  const SolveReport rs = serial.solve_copy(cg, xs);
  const SolveReport rd = dist.solve_copy(cg, xd);
  ASSERT_TRUE(rs.converged());
  ASSERT_TRUE(rd.converged());
  EXPECT_GT(rs.iterations, 50);
  EXPECT_LE(std::abs(rd.iterations - rs.iterations), 2 + rs.iterations / 50);
  EXPECT_LT(rd.relative_residual, 1e-8);
}

// A distributed system's VTU: every rank writes its own cells to a piece,
// rank 0 the record naming them; the pieces hold every cell once.
TEST(Distributed, WritesParallelVtu) {
  const Problem problem = test_problem();
  const Mesh mesh = test_mesh();
  FeProblem fe(mesh, problem, {1, true});
  fe.assemble();
  LinearSolverOptions o;
  ASSERT_TRUE(fe.solve(o).converged());
  // Rank 0 makes the directory (temp_dir empties it) before anyone writes.
  std::string where = mpi_rank() == 0 ? test::temp_dir().string() : std::string();
  int length = static_cast<int>(where.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, MPI_COMM_WORLD);
  where.resize(length);
  MPI_Bcast(where.data(), length, MPI_CHAR, 0, MPI_COMM_WORLD);
  const std::filesystem::path dir = where;
  const std::string path = (dir / "u.vtu").string();
  const std::vector<int> owners = fe.cell_owners();
  fe.write_vtu(path, {{"owner", std::vector<double>(owners.begin(), owners.end())}});
  MPI_Barrier(MPI_COMM_WORLD);
  const auto [stem, pieces] = parallel_vtu_names(path, mpi_size());
  EXPECT_EQ(stem, (dir / "u").string());
  std::ifstream record(stem + ".pvtu");
  ASSERT_TRUE(record) << stem << ".pvtu";
  const std::string text((std::istreambuf_iterator<char>(record)), {});
  EXPECT_FALSE(std::filesystem::exists(path));
  int cells = 0;
  for (const auto& piece : pieces) {
    EXPECT_NE(text.find("Source=\"" + piece + "\""), std::string::npos) << piece;
    std::ifstream in(dir / piece);
    ASSERT_TRUE(in) << piece;
    const std::string vtu((std::istreambuf_iterator<char>(in)), {});
    const auto at = vtu.find("NumberOfCells=\"");
    ASSERT_NE(at, std::string::npos);
    cells += std::stoi(vtu.substr(at + 15));
  }
  EXPECT_EQ(cells, mesh.n_triangles());
}

// The adaptation loop on the distributed system equals the loop each rank
// runs alone (every rank remeshes the same gathered solution): with every
// solve to 1e-12, the meshes and errors agree on every cycle to 1e-8.
TEST(Distributed, AdaptLoopEqualsTheOneRankLoop) {
  ProblemFile f = read_problem_file(test::problems_dir() + "/smooth-aniso.prm",
                                    {"Co-adaptation/enabled=false", "Co-adaptation/compare=false",
                                     "Co-adaptation/stopping share=0", "Solver/tolerance=1e-12",
                                     "Adaptation/cycles=5", "Output/vtu=false"});
  StudyOptions o;
  o.write_cycle_files = false;
  f.solver.distributed = false;
  const StudyReport one = run_adaptive_study(f, o);
  f.solver.distributed = true;
  const StudyReport all = run_adaptive_study(f, o);
  ASSERT_EQ(one.cycles.size(), 5u);
  ASSERT_EQ(all.cycles.size(), one.cycles.size());
  for (std::size_t k = 0; k < one.cycles.size(); ++k) {
    const CycleRecord &a = one.cycles[k], &b = all.cycles[k];
    EXPECT_EQ(a.n_dofs, b.n_dofs) << "cycle " << k;
    EXPECT_EQ(a.n_cells, b.n_cells) << "cycle " << k;
    EXPECT_NEAR(*b.error_H1, *a.error_H1, 1e-8 * *a.error_H1) << "cycle " << k;
    EXPECT_NEAR(*b.error_L2, *a.error_L2, 1e-8 * *a.error_L2) << "cycle " << k;
    EXPECT_NEAR(*b.estimate, *a.estimate, 1e-8 * *a.estimate) << "cycle " << k;
    EXPECT_EQ(a.solver.rows_per_rank.size(), 1u);
    ASSERT_EQ(static_cast<int>(b.solver.rows_per_rank.size()), mpi_size());
    int rows = 0;
    for (const int r : b.solver.rows_per_rank) {
      EXPECT_GT(r, 0);
      rows += r;
    }
    EXPECT_EQ(rows, b.n_dofs);
  }
}

// The loop's own choice: distributed exactly when the solve is.
TEST(Distributed, FollowsTheSolver) {
  LinearSolverOptions o;
  EXPECT_TRUE(fe_options_for(2, o).distributed);
  EXPECT_EQ(fe_options_for(2, o).degree, 2);
  o.distributed = false;
  EXPECT_FALSE(fe_options_for(1, o).distributed);
  o.distributed = true;
  o.type = SolverType::Direct;
  EXPECT_FALSE(fe_options_for(1, o).distributed);
}

INSTANTIATE_TEST_SUITE_P(Degrees, Distributed, ::testing::Values(1, 2),
                         [](const ::testing::TestParamInfo<int>& p) {
                           return "P" + std::to_string(p.param);
                         });

// The estimation split over the ranks (each its block of vertices, triangles
// and edges, gathered) is bitwise the serial one: both ZZ estimates, the
// residual estimate and the error model, P1 and P2 (P2's gradient recovery
// stays whole), with Dirichlet and Neumann sides.
TEST(Distributed, SplitEstimatorsEqualTheSerialOnesBitwise) {
  const Mesh mesh = test_mesh();
  const MeshTopology topo(mesh);
  const Problem problem = test_problem();
  const auto f = [](const Point2& p) {
    return std::sin(3 * p[0]) * std::cos(2 * p[1]) + p[0] * p[1];
  };
  for (const int degree : {1, 2}) {
    SCOPED_TRACE(degree);
    NodalField u{degree, {}, {}};
    for (const auto& p : mesh.points) u.vertex_values.push_back(f(p));
    if (degree == 2)
      for (const auto& e : topo.edges()) {
        const Point2& a = mesh.points[e[0]];
        const Point2& b = mesh.points[e[1]];
        u.edge_values.push_back(f({0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])}));
      }
    const auto [zz, zz_energy] = zz_estimates(topo, u, GradientRecovery::Ppr, problem);
    const auto [zz_c, zz_energy_c] = zz_estimates(topo, u, GradientRecovery::Ppr, problem, true);
    EXPECT_EQ(zz.cell_squared, zz_c.cell_squared);
    EXPECT_EQ(zz_energy.cell_squared, zz_energy_c.cell_squared);
    EXPECT_EQ(zz.total, zz_c.total);
    const ErrorEstimate r = residual_estimate(topo, u, problem);
    const ErrorEstimate r_c = residual_estimate(topo, u, problem, true);
    EXPECT_EQ(r.cell_squared, r_c.cell_squared);
    EXPECT_EQ(r.total, r_c.total);
    EXPECT_GT(r.total, 0);
    const auto Q = error_model(topo, u, HessianRecovery::LeastSquares);
    const auto Q_c = error_model(topo, u, HessianRecovery::LeastSquares, true);
    ASSERT_EQ(Q.size(), Q_c.size());
    int differ = 0;
    for (std::size_t v = 0; v < Q.size(); ++v)
      differ += !(Q[v].m11 == Q_c[v].m11 && Q[v].m12 == Q_c[v].m12 && Q[v].m22 == Q_c[v].m22);
    EXPECT_EQ(differ, 0);
  }
}
