// Tetrahedral finite elements: deal.II's FE_SimplexP<3>. Like fe_problem.cpp,
// the only place with deal.II's 3D FE headers; plain coadapt data crosses.
#include "coadapt/solver/fe_problem3.hpp"

#include <deal.II/base/function.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/vector_tools.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <unordered_map>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "dealii_messages.hpp"
#include "dealii_system.hpp"

namespace coadapt {

namespace {

using namespace dealii;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
inline Point3 to_point3(const Point<3>& p) { return {p[0], p[1], p[2]}; }

/// A face's key: its sorted vertex triple packed in 64 bits (21 bits each).
std::uint64_t face_key(std::array<unsigned, 3> v) {
  std::sort(v.begin(), v.end());
  return (static_cast<std::uint64_t>(v[0]) << 42) | (static_cast<std::uint64_t>(v[1]) << 21) | v[2];
}

class ScalarFunction3 : public Function<3> {
 public:
  explicit ScalarFunction3(std::function<double(const Point3&)> f) : f_(std::move(f)) {}
  double value(const Point<3>& p, const unsigned int = 0) const override {
    return f_(to_point3(p));
  }

 private:
  std::function<double(const Point3&)> f_;
};

/// K as a symmetric tensor, checked positive definite (Sylvester's criterion)
/// at `x`: an indefinite K makes the problem ill-posed, and the message names
/// where.
Tensor<2, 3> spd_tensor(const std::array<double, 6>& k, const Point3& x) {
  const double m1 = k[0], m2 = k[0] * k[3] - k[1] * k[1];
  const double m3 = k[0] * (k[3] * k[5] - k[4] * k[4]) - k[1] * (k[1] * k[5] - k[4] * k[2]) +
                    k[2] * (k[1] * k[4] - k[3] * k[2]);
  COADAPT_CHECK(m1 > 0 && m2 > 0 && m3 > 0,
                "Problem/diffusion is not symmetric positive definite at (", x[0], ", ", x[1], ", ",
                x[2], "): K11..K33 = (", k[0], ", ", k[1], ", ", k[2], ", ", k[3], ", ", k[4], ", ",
                k[5], "), leading minors ", m1, ", ", m2, ", ", m3);
  Tensor<2, 3> K;
  K[0][0] = k[0];
  K[0][1] = K[1][0] = k[1];
  K[0][2] = K[2][0] = k[2];
  K[1][1] = k[3];
  K[1][2] = K[2][1] = k[4];
  K[2][2] = k[5];
  return K;
}

}  // namespace

struct FeProblem3::Impl {
  Impl(const VolumeMesh& m, const Problem& p, int degree)
      : mesh(m), problem(p), fe(degree), mapping(FE_SimplexP<3>(1)), dof(tria) {}

  const VolumeMesh& mesh;
  const Problem& problem;
  Triangulation<3> tria;
  FE_SimplexP<3> fe;
  MappingFE<3> mapping;
  DoFHandler<3> dof;
  AffineConstraints<double> constraints;
  SparsityPattern sparsity;
  SparseMatrix<double> matrix;
  Vector<double> system_rhs, solution_vec;
  CsrMatrix csr;
  std::vector<double> rhs, solution;
  bool assembled = false;
  double setup_s = 0, assemble_s = 0;
};

FeProblem3::FeProblem3(const VolumeMesh& mesh, const Problem& problem, const FeOptions& options) {
  COADAPT_CHECK(options.degree == 1 || options.degree == 2,
                "Discretization/degree = ", options.degree, " is not supported (1 or 2)");
  COADAPT_CHECK(problem.dimension() == 3, "a 2D problem on a tetrahedral mesh");
  COADAPT_CHECK(!mesh.tetrahedra.empty(), "FE discretisation: the 3D mesh has no tetrahedra");
  COADAPT_CHECK(mesh.n_vertices() < (1 << 21), "FE discretisation: ", mesh.n_vertices(),
                " vertices (at most 2^21 in 3D)");
  const auto start = Clock::now();
  const auto check = mesh.check();
  COADAPT_CHECK(check.ok, "FE discretisation: invalid mesh: ", check.message);
  problem.check_markers(mesh);
  impl_ = std::make_unique<Impl>(mesh, problem, options.degree);
  auto& d = *impl_;

  std::vector<Point<3>> vertices(mesh.n_vertices());
  for (int v = 0; v < mesh.n_vertices(); ++v)
    vertices[v] = Point<3>(mesh.points[v][0], mesh.points[v][1], mesh.points[v][2]);
  std::vector<CellData<3>> cells(mesh.n_tetrahedra(), CellData<3>(4));
  for (int t = 0; t < mesh.n_tetrahedra(); ++t) {
    for (int i = 0; i < 4; ++i) cells[t].vertices[i] = static_cast<unsigned>(mesh.tetrahedra[t][i]);
    const int region = mesh.tetrahedron_regions.empty() ? 0 : mesh.tetrahedron_regions[t];
    cells[t].material_id = region >= 0 ? static_cast<types::material_id>(region) : 0;
  }
  try {
    d.tria.create_triangulation(vertices, cells, SubCellData());
  } catch (const ExceptionBase& e) {
    throw InputError(detail::concat("deal.II rejected the 3D mesh: ", dealii_message(e)));
  }
  std::unordered_map<std::uint64_t, int> marker_of;
  marker_of.reserve(mesh.triangles.size());
  for (int f = 0; f < mesh.n_triangles(); ++f) {
    const auto& T = mesh.triangles[f];
    marker_of[face_key({static_cast<unsigned>(T[0]), static_cast<unsigned>(T[1]),
                        static_cast<unsigned>(T[2])})] = mesh.triangle_markers[f];
  }
  for (const auto& cell : d.tria.active_cell_iterators())
    for (const auto f : cell->face_indices()) {
      const auto face = cell->face(f);
      if (!face->at_boundary()) continue;
      const auto it = marker_of.find(
          face_key({face->vertex_index(0), face->vertex_index(1), face->vertex_index(2)}));
      COADAPT_CHECK(it != marker_of.end(), "FE discretisation: the boundary face (",
                    face->vertex_index(0), ", ", face->vertex_index(1), ", ", face->vertex_index(2),
                    ") of the 3D mesh is not among its triangles, so it "
                    "has no boundary marker");
      COADAPT_CHECK(it->second >= 0, "boundary marker ", it->second, " must be >= 0");
      face->set_boundary_id(static_cast<types::boundary_id>(it->second));
    }
  d.dof.distribute_dofs(d.fe);

  ScalarFunction3 g([&problem](const Point3& p) { return problem.dirichlet_value(p); });
  std::map<types::boundary_id, const Function<3>*> dirichlet;
  for (const int m : std::set<int>(mesh.triangle_markers.begin(), mesh.triangle_markers.end()))
    if (problem.is_dirichlet(m)) dirichlet[static_cast<types::boundary_id>(m)] = &g;
  VectorTools::interpolate_boundary_values(d.mapping, d.dof, dirichlet, d.constraints);
  d.constraints.close();

  DynamicSparsityPattern dsp(d.dof.n_dofs());
  DoFTools::make_sparsity_pattern(d.dof, dsp, d.constraints, false);
  d.sparsity.copy_from(dsp);
  d.setup_s = seconds_since(start);
}

FeProblem3::~FeProblem3() = default;

int FeProblem3::n_dofs() const { return static_cast<int>(impl_->dof.n_dofs()); }
int FeProblem3::degree() const { return static_cast<int>(impl_->fe.degree); }
double FeProblem3::setup_seconds() const { return impl_->setup_s; }
double FeProblem3::assemble_seconds() const { return impl_->assemble_s; }

void FeProblem3::assemble() {
  auto& d = *impl_;
  const auto start = Clock::now();
  d.matrix.reinit(d.sparsity);
  d.system_rhs.reinit(d.dof.n_dofs());
  const unsigned p = d.fe.degree;
  const QGaussSimplex<3> quadrature(p + 1);
  const QGaussSimplex<2> face_quadrature(p + 1);
  FEValues<3> fv(d.mapping, d.fe, quadrature,
                 update_values | update_gradients | update_quadrature_points | update_JxW_values);
  FEFaceValues<3> ffv(d.mapping, d.fe, face_quadrature,
                      update_values | update_quadrature_points | update_JxW_values);
  const unsigned n = d.fe.n_dofs_per_cell();
  FullMatrix<double> cell_matrix(n, n);
  Vector<double> cell_rhs(n);
  std::vector<types::global_dof_index> dofs(n);
  std::vector<Tensor<1, 3>> k_grad(n);
  const Problem& problem = d.problem;

  for (const auto& cell : d.dof.active_cell_iterators()) {
    fv.reinit(cell);
    cell_matrix = 0;
    cell_rhs = 0;
    for (unsigned q = 0; q < quadrature.size(); ++q) {
      const Point3 x = to_point3(fv.quadrature_point(q));
      const Tensor<2, 3> K = spd_tensor(problem.diffusion(x), x);
      const double c = problem.reaction(x);
      const double f = problem.rhs(x);
      const double jxw = fv.JxW(q);
      for (unsigned i = 0; i < n; ++i) k_grad[i] = K * fv.shape_grad(i, q);
      for (unsigned i = 0; i < n; ++i) {
        const double phi_i = fv.shape_value(i, q);
        for (unsigned j = 0; j <= i; ++j)
          cell_matrix(i, j) +=
              (k_grad[i] * fv.shape_grad(j, q) + c * phi_i * fv.shape_value(j, q)) * jxw;
        cell_rhs(i) += f * phi_i * jxw;
      }
    }
    for (unsigned i = 0; i < n; ++i)
      for (unsigned j = i + 1; j < n; ++j) cell_matrix(i, j) = cell_matrix(j, i);
    for (const auto face : cell->face_indices()) {
      if (!cell->face(face)->at_boundary() ||
          !problem.is_neumann(static_cast<int>(cell->face(face)->boundary_id())))
        continue;
      ffv.reinit(cell, face);
      for (unsigned q = 0; q < face_quadrature.size(); ++q) {
        const double gn = problem.neumann_value(to_point3(ffv.quadrature_point(q)));
        for (unsigned i = 0; i < n; ++i) cell_rhs(i) += gn * ffv.shape_value(i, q) * ffv.JxW(q);
      }
    }
    cell->get_dof_indices(dofs);
    d.constraints.distribute_local_to_global(cell_matrix, cell_rhs, dofs, d.matrix, d.system_rhs);
  }
  copy_to_csr(d.matrix, d.csr);
  d.rhs.assign(d.system_rhs.begin(), d.system_rhs.end());
  d.solution.assign(d.dof.n_dofs(), 0.0);
  impose_dirichlet(d.constraints, d.solution);
  d.assembled = true;
  d.assemble_s = seconds_since(start);
}

const CsrMatrix& FeProblem3::matrix() const {
  COADAPT_VERIFY(impl_->assembled, "assemble() first");
  return impl_->csr;
}
const std::vector<double>& FeProblem3::rhs() const {
  COADAPT_VERIFY(impl_->assembled, "assemble() first");
  return impl_->rhs;
}

SolveReport FeProblem3::solve(const LinearSolverOptions& options) {
  COADAPT_VERIFY(impl_->assembled, "assemble() first");
  auto& d = *impl_;
  SolveReport report = solve_linear(d.csr, d.rhs, d.solution, options);
  set_solution(d.solution);
  return report;
}

void FeProblem3::set_solution(const std::vector<double>& x) {
  auto& d = *impl_;
  COADAPT_CHECK(x.size() == d.dof.n_dofs(), "solution has ", x.size(), " values for ",
                d.dof.n_dofs(), " degrees of freedom");
  d.solution_vec.reinit(d.dof.n_dofs());
  std::copy(x.begin(), x.end(), d.solution_vec.begin());
  d.constraints.distribute(d.solution_vec);
  d.solution.assign(d.solution_vec.begin(), d.solution_vec.end());
}

const std::vector<double>& FeProblem3::solution() const { return impl_->solution; }

namespace {
std::vector<types::global_dof_index> vertex_dofs(const DoFHandler<3>& dof, int n_vertices) {
  std::vector<types::global_dof_index> out(n_vertices, numbers::invalid_dof_index);
  for (const auto& cell : dof.active_cell_iterators())
    for (const auto v : cell->vertex_indices())
      out[cell->vertex_index(v)] = cell->vertex_dof_index(v, 0);
  for (std::size_t a = 0; a < out.size(); ++a)
    COADAPT_VERIFY(out[a] != numbers::invalid_dof_index, "vertex ", a,
                   " without a degree of freedom");
  return out;
}
}  // namespace

std::vector<double> FeProblem3::vertex_values() const {
  const auto& d = *impl_;
  COADAPT_VERIFY(d.solution_vec.size() == d.dof.n_dofs(), "solve() first");
  const auto dofs = vertex_dofs(d.dof, d.mesh.n_vertices());
  std::vector<double> out(dofs.size());
  for (std::size_t a = 0; a < dofs.size(); ++a) out[a] = d.solution_vec[dofs[a]];
  return out;
}

void FeProblem3::set_initial_guess(const std::function<double(const Point3&)>& f) {
  auto& d = *impl_;
  COADAPT_VERIFY(d.assembled, "assemble() first");
  // Once per degree of freedom at its support point (vertices, and the
  // midpoints of straight edges for P2), not through FEValues per cell.
  const int nv = d.mesh.n_vertices();
  const auto vertex_dof = vertex_dofs(d.dof, nv);
  std::vector<double> v(d.dof.n_dofs(), 0.0);
  for (int a = 0; a < nv; ++a) v[vertex_dof[a]] = f(d.mesh.points[a]);
  if (d.fe.degree == 2) {
    std::vector<char> done(d.dof.n_dofs(), 0);
    for (const auto& cell : d.dof.active_cell_iterators())
      for (const auto l : cell->line_indices()) {
        const auto line = cell->line(l);
        const auto k = line->dof_index(0);
        if (done[k]) continue;
        done[k] = 1;
        const auto& a = d.mesh.points[line->vertex_index(0)];
        const auto& b = d.mesh.points[line->vertex_index(1)];
        v[k] = f({0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])});
      }
  }
  impose_dirichlet(d.constraints, v);
  d.solution = std::move(v);
}

ErrorNorms FeProblem3::errors() const {
  const auto& d = *impl_;
  COADAPT_CHECK(d.problem.has_exact_solution(), "error norms need an exact solution");
  COADAPT_VERIFY(d.solution_vec.size() == d.dof.n_dofs(), "solve() first");
  const QWitherdenVincentSimplex<3> quadrature(d.fe.degree + 2);
  FEValues<3> fv(d.mapping, d.fe, quadrature,
                 update_values | update_gradients | update_quadrature_points | update_JxW_values);
  std::vector<double> values(quadrature.size());
  std::vector<Tensor<1, 3>> grads(quadrature.size());
  ErrorNorms out;
  out.cell_L2_squared.assign(d.tria.n_active_cells(), 0.0);
  out.cell_H1_squared.assign(d.tria.n_active_cells(), 0.0);
  double l2 = 0, h1 = 0, en = 0;
  for (const auto& cell : d.dof.active_cell_iterators()) {
    fv.reinit(cell);
    fv.get_function_values(d.solution_vec, values);
    fv.get_function_gradients(d.solution_vec, grads);
    double cl2 = 0, ch1 = 0;
    for (unsigned q = 0; q < quadrature.size(); ++q) {
      const Point3 x = to_point3(fv.quadrature_point(q));
      const double e = d.problem.exact_solution(x) - values[q];
      const auto g = d.problem.exact_gradient(x);
      Tensor<1, 3> eg;
      for (int i = 0; i < 3; ++i) eg[i] = g[i] - grads[q][i];
      cl2 += e * e * fv.JxW(q);
      ch1 += (eg * eg) * fv.JxW(q);
      en += (eg * (spd_tensor(d.problem.diffusion(x), x) * eg)) * fv.JxW(q);
    }
    out.cell_L2_squared[cell->active_cell_index()] = cl2;
    out.cell_H1_squared[cell->active_cell_index()] = ch1;
    l2 += cl2;
    h1 += ch1;
  }
  out.L2 = std::sqrt(l2);
  out.H1 = std::sqrt(h1);
  out.energy = std::sqrt(std::max(en, 0.0));
  return out;
}

void FeProblem3::write_vtu(const std::string& path,
                           const std::map<std::string, std::vector<double>>& cell_fields) const {
  const auto& d = *impl_;
  COADAPT_VERIFY(d.solution_vec.size() == d.dof.n_dofs(), "solve() first");
  DataOut<3> out;
  out.attach_dof_handler(d.dof);
  out.add_data_vector(d.solution_vec, "u");
  Vector<double> exact, error;
  if (d.problem.has_exact_solution()) {
    exact.reinit(d.dof.n_dofs());
    ScalarFunction3 u([&](const Point3& p) { return d.problem.exact_solution(p); });
    VectorTools::interpolate(d.mapping, d.dof, u, exact);
    error = d.solution_vec;
    error -= exact;
    out.add_data_vector(exact, "u_exact");
    out.add_data_vector(error, "u_h_minus_u_exact");
  }
  std::vector<Vector<double>> fields;
  fields.reserve(cell_fields.size());
  std::vector<std::string> names;
  for (const auto& [name, values] : cell_fields) {
    COADAPT_VERIFY(values.size() == d.tria.n_active_cells(), "cell field '", name, "' has ",
                   values.size(), " values for ", d.tria.n_active_cells(), " cells");
    fields.emplace_back(values.begin(), values.end());
    names.push_back(name);
  }
  Vector<double> region(d.tria.n_active_cells());
  for (const auto& cell : d.tria.active_cell_iterators())
    region[cell->active_cell_index()] = cell->material_id();
  for (std::size_t i = 0; i < fields.size(); ++i)
    out.add_data_vector(fields[i], names[i], DataOut<3>::type_cell_data);
  out.add_data_vector(region, "region", DataOut<3>::type_cell_data);
  out.build_patches(d.mapping, d.fe.degree);
  // zlib at its best compression costs more than the solve on large meshes.
  DataOutBase::VtkFlags flags;
  flags.compression_level = DataOutBase::VtkFlags::best_speed;
  out.set_flags(flags);
  write_file_atomically(path, [&](std::ostream& os) { out.write_vtu(os); });
}

}  // namespace coadapt
