#pragma once
// What the 2D and 3D finite-element classes share on the deal.II side: the
// copy of the assembled matrix into coadapt's CSR and the start vector with
// the Dirichlet values. Private to coadapt::solver.

#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/sparse_matrix.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "coadapt/solver/linear_solver.hpp"

namespace coadapt {

/// `m` as CSR with sorted columns (deal.II stores the diagonal first).
inline void copy_to_csr(const dealii::SparseMatrix<double>& m, CsrMatrix& A) {
  const unsigned n_rows = m.m();
  A.n_rows = static_cast<int>(n_rows);
  A.row_ptr.assign(n_rows + 1, 0);
  A.col_idx.resize(m.n_nonzero_elements());
  A.values.resize(m.n_nonzero_elements());
  std::vector<std::pair<int, double>> row;
  std::size_t k = 0;
  for (unsigned i = 0; i < n_rows; ++i) {
    row.clear();
    for (auto it = m.begin(i); it != m.end(i); ++it)
      row.emplace_back(static_cast<int>(it->column()), it->value());
    std::sort(row.begin(), row.end());
    for (const auto& [c, v] : row) {
      A.col_idx[k] = c;
      A.values[k] = v;
      ++k;
    }
    A.row_ptr[i + 1] = static_cast<int>(k);
  }
  A.col_idx.resize(k);
  A.values.resize(k);
}

/// Sets the Dirichlet rows of `x` to their values: the constrained rows of
/// the condensed system are then already solved.
inline void impose_dirichlet(const dealii::AffineConstraints<double>& constraints,
                             std::vector<double>& x) {
  for (const auto& line : constraints.get_lines())
    if (line.entries.empty()) x[line.index] = line.inhomogeneity;
}

}  // namespace coadapt
