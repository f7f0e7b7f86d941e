// The finite-element part of coadapt: deal.II simplex Lagrange elements.
// This is the only translation unit with deal.II's FE headers (they cost ~25 s
// each to compile); everything crosses the seam as plain coadapt data.
#include "coadapt/solver/fe_problem.hpp"

#include <deal.II/base/function.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/grid/manifold_lib.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/vector_tools.h>
#include <metis.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <set>
#include <unordered_map>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/solver/mpi.hpp"
#include "dealii_messages.hpp"
#include "dealii_system.hpp"

namespace coadapt {

namespace {

using namespace dealii;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
inline Point2 to_point2(const Point<2>& p) { return {p[0], p[1]}; }
inline std::uint64_t edge_key(unsigned a, unsigned b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
}

/// A scalar function of the problem as a deal.II Function.
class ScalarFunction : public Function<2> {
 public:
  explicit ScalarFunction(std::function<double(const Point2&)> f) : f_(std::move(f)) {}
  double value(const Point<2>& p, const unsigned int = 0) const override {
    return f_(to_point2(p));
  }

 private:
  std::function<double(const Point2&)> f_;
};

/// One entry of the condensed system: a matrix entry, or (column −1) a
/// right-hand-side entry.
struct Triplet {
  int row, col;
  double value;
};

/// Sends every triplet to the rank owning its row (`first[r]`: the first row
/// of rank r, `first[size]` = n) and returns the ones this rank receives,
/// grouped by source rank in the order they were added.
std::vector<Triplet> exchange_triplets(const std::vector<Triplet>& mine,
                                       const std::vector<int>& first) {
  const int size = static_cast<int>(first.size()) - 1;
  const auto rank_of = [&](int row) {
    return static_cast<int>(std::upper_bound(first.begin(), first.end(), row) - first.begin()) - 1;
  };
  // A counting sort by destination (stable: the cells' order is kept).
  std::vector<int> count(size, 0), send_counts(size), send_displs(size), recv_counts(size),
      recv_displs(size);
  std::vector<int> dest(mine.size());
  for (std::size_t k = 0; k < mine.size(); ++k) count[dest[k] = rank_of(mine[k].row)]++;
  std::vector<int> at(size, 0);
  for (int r = 1; r < size; ++r) at[r] = at[r - 1] + count[r - 1];
  std::vector<Triplet> send(mine.size());
  for (int r = 0; r < size; ++r) {
    send_counts[r] = count[r] * static_cast<int>(sizeof(Triplet));
    send_displs[r] = at[r] * static_cast<int>(sizeof(Triplet));
  }
  for (std::size_t k = 0; k < mine.size(); ++k) send[at[dest[k]]++] = mine[k];
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  int total = 0;
  for (int r = 0; r < size; ++r) {
    recv_displs[r] = total;
    total += recv_counts[r];
  }
  std::vector<Triplet> out(total / sizeof(Triplet));
  MPI_Alltoallv(send.data(), send_counts.data(), send_displs.data(), MPI_BYTE, out.data(),
                recv_counts.data(), recv_displs.data(), MPI_BYTE, MPI_COMM_WORLD);
  return out;
}

// The triangles adjacent to each across an edge (CSR), through the
// vertices' triangle lists.
void triangle_adjacency(const Mesh& mesh, std::vector<idx_t>& xadj, std::vector<idx_t>& adjncy) {
  const int nv = mesh.n_vertices(), nt = mesh.n_triangles();
  std::vector<int> start(nv + 1, 0);
  for (const auto& t : mesh.triangles)
    for (const int v : t) start[v + 1]++;
  for (int v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<int> tris(start[nv]);
  {
    std::vector<int> at(start.begin(), start.end() - 1);
    for (int t = 0; t < nt; ++t)
      for (const int v : mesh.triangles[t]) tris[at[v]++] = t;
  }
  xadj.assign(nt + 1, 0);
  adjncy.clear();
  adjncy.reserve(3 * static_cast<std::size_t>(nt));
  for (int t = 0; t < nt; ++t) {
    const auto& tri = mesh.triangles[t];
    for (int i = 0; i < 3; ++i) {
      const int a = tri[i], b = tri[(i + 1) % 3];
      for (int k = start[a]; k < start[a + 1]; ++k) {
        const int s = tris[k];
        const auto& o = mesh.triangles[s];
        if (s != t && (o[0] == b || o[1] == b || o[2] == b)) {
          adjncy.push_back(s);
          break;
        }
      }
    }
    xadj[t + 1] = static_cast<idx_t>(adjncy.size());
  }
}

/// Triangles per node of the graph METIS partitions.
constexpr int kBlock = 16;

// METIS k-way on rank 0, the triangles' ranks broadcast: every rank then
// has the same partition whatever METIS would do on each. METIS's cost
// grows faster than the mesh and would dominate the distributed set-up, so
// it partitions blocks of kBlock triangles consecutive along a Morton curve
// of their centroids (compact patches), weighted by the edges between them.
std::vector<int> partition_cells(const Mesh& mesh) {
  idx_t size = mpi_size();
  const int n = mesh.n_triangles();
  static_assert(sizeof(idx_t) == sizeof(int), "METIS with 32-bit indices");
  std::vector<int> owner(n, 0);
  if (mpi_rank() == 0) {
    // Morton order of the centroids, quantised to 16 bits per axis.
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (const auto& p : mesh.points)
      for (int a = 0; a < 2; ++a) {
        lo[a] = std::min(lo[a], p[a]);
        hi[a] = std::max(hi[a], p[a]);
      }
    const auto spread = [](std::uint32_t v) {  // the bits of v at even places
      v &= 0xffff;
      v = (v | (v << 8)) & 0x00ff00ff;
      v = (v | (v << 4)) & 0x0f0f0f0f;
      v = (v | (v << 2)) & 0x33333333;
      return (v | (v << 1)) & 0x55555555;
    };
    std::vector<std::uint64_t> order(n);
    for (int t = 0; t < n; ++t) {
      std::uint32_t q[2];
      for (int a = 0; a < 2; ++a) {
        const auto& tri = mesh.triangles[t];
        const double c =
            (mesh.points[tri[0]][a] + mesh.points[tri[1]][a] + mesh.points[tri[2]][a]) / 3;
        const double u = hi[a] > lo[a] ? (c - lo[a]) / (hi[a] - lo[a]) : 0.0;
        q[a] = static_cast<std::uint32_t>(std::clamp(u, 0.0, 1.0) * 65535.0);
      }
      order[t] = (static_cast<std::uint64_t>(spread(q[0]) | (spread(q[1]) << 1)) << 32) |
                 static_cast<std::uint32_t>(t);
    }
    std::sort(order.begin(), order.end());
    const idx_t n_blocks = (n + kBlock - 1) / kBlock;
    std::vector<int> block(n);
    for (int k = 0; k < n; ++k) block[static_cast<std::uint32_t>(order[k])] = k / kBlock;

    std::vector<idx_t> xadj, adjncy;
    triangle_adjacency(mesh, xadj, adjncy);
    std::vector<idx_t> bxadj(n_blocks + 1, 0), badj, bwgt, vwgt(n_blocks, 0);
    std::vector<int> near;
    for (idx_t b = 0; b < n_blocks; ++b) {
      near.clear();
      for (int k = b * kBlock; k < std::min(n, (b + 1) * kBlock); ++k) {
        const int t = static_cast<std::uint32_t>(order[k]);
        vwgt[b]++;
        for (idx_t e = xadj[t]; e < xadj[t + 1]; ++e)
          if (block[adjncy[e]] != b) near.push_back(block[adjncy[e]]);
      }
      std::sort(near.begin(), near.end());
      for (std::size_t k = 0; k < near.size();) {
        std::size_t j = k;
        while (j < near.size() && near[j] == near[k]) ++j;
        badj.push_back(near[k]);
        bwgt.push_back(static_cast<idx_t>(j - k));
        k = j;
      }
      bxadj[b + 1] = static_cast<idx_t>(badj.size());
    }
    std::vector<idx_t> part(n_blocks, 0);
    idx_t nb = n_blocks, constraints = 1, cut = 0;
    idx_t options[METIS_NOPTIONS];
    METIS_SetDefaultOptions(options);
    const int status = size > 1 && n_blocks > 1
                           ? METIS_PartGraphKway(&nb, &constraints, bxadj.data(), badj.data(),
                                                 vwgt.data(), nullptr, bwgt.data(), &size, nullptr,
                                                 nullptr, options, &cut, part.data())
                           : METIS_OK;
    COADAPT_VERIFY(status == METIS_OK, "METIS failed to partition ", n_blocks,
                   " blocks of triangles (status ", status, ")");
    for (int t = 0; t < n; ++t) owner[t] = part[block[t]];
  }
  MPI_Bcast(owner.data(), n, MPI_INT, 0, MPI_COMM_WORLD);
  return owner;
}

// The index in `edges` (= unique_edges(mesh), sorted) of the edge (a, b).
int edge_index(const std::vector<std::array<int, 2>>& edges, int a, int b) {
  const std::array<int, 2> key{std::min(a, b), std::max(a, b)};
  const auto it = std::lower_bound(edges.begin(), edges.end(), key);
  COADAPT_VERIFY(it != edges.end() && *it == key, "cell edge missing from unique_edges");
  return static_cast<int>(it - edges.begin());
}

// The index in `edges` (= unique_edges(mesh)) of each triangle's edge i
// (from vertex i to vertex i + 1).
std::vector<std::array<int, 3>> triangle_edges(const Mesh& mesh,
                                               const std::vector<std::array<int, 2>>& edges) {
  std::vector<std::array<int, 3>> out(mesh.n_triangles());
  for (int t = 0; t < mesh.n_triangles(); ++t)
    for (int i = 0; i < 3; ++i)
      out[t][i] = edge_index(edges, mesh.triangles[t][i], mesh.triangles[t][(i + 1) % 3]);
  return out;
}

}  // namespace

std::pair<std::string, std::vector<std::string>> parallel_vtu_names(const std::string& path,
                                                                    int ranks) {
  namespace fs = std::filesystem;
  fs::path p(path);
  if (p.extension() == ".vtu") p.replace_extension();
  const std::string stem = p.string(), name = p.filename().string();
  std::vector<std::string> pieces;
  for (int r = 0; r < ranks; ++r) pieces.push_back(detail::concat(name, "-", r, ".vtu"));
  return {stem, pieces};
}

struct FeProblem::Impl {
  /// A curved domain gets a mapping of the element's degree: P2 on a disc
  /// with straight-sided triangles would lose its rate to the boundary's
  /// O(h²) geometry error.
  Impl(const Mesh& m, const Problem& p, int degree, bool curved)
      : mesh(m), problem(p), fe(degree), mapping(FE_SimplexP<2>(curved ? degree : 1)), dof(tria) {}

  const Mesh& mesh;
  const Problem& problem;
  Triangulation<2> tria;  ///< the mesh, or (distributed) this rank's cells and ghosts
  FE_SimplexP<2> fe;
  MappingFE<2> mapping;
  DoFHandler<2> dof;
  AffineConstraints<double> constraints;  ///< in the global numbering
  /// Distributed: the same, in `dof`'s numbering (the local assembly's).
  AffineConstraints<double> local_constraints;
  SparsityPattern sparsity;
  SparseMatrix<double> matrix;
  Vector<double> system_rhs;
  Vector<double> solution_vec;  ///< the solution at `dof`'s DoFs
  CsrRowBlock block;            ///< the matrix, or this rank's rows of it
  CsrMatrix& csr = block.rows;
  std::vector<double> rhs;       ///< this rank's rows
  std::vector<double> solution;  ///< all DoFs, global numbering
  bool solved = false;
  bool assembled = false;
  double setup_s = 0, assemble_s = 0;

  /// Distributed: every rank holds the whole `mesh` but builds `tria` from
  /// its own triangles and the ghost layer (every triangle sharing a vertex
  /// with one of its own: then each DoF of its cells sees all its boundary
  /// faces, and is constrained as in the serial system).
  bool distributed = false;
  int rank = 0;
  int n_global = 0;
  std::vector<int> cell_owner;                      ///< per mesh triangle
  std::vector<int> first_row;                       ///< per rank, and n_global
  std::vector<int> node_dof;                        ///< per node: vertices, then (P2) unique_edges
  std::vector<int> cells;                           ///< tria's cell → mesh triangle
  std::vector<int> vertex;                          ///< tria's vertex → mesh vertex
  std::vector<char> owned;                          ///< per tria cell
  std::vector<types::global_dof_index> global_dof;  ///< per `dof` DoF
  std::vector<std::array<int, 2>> edges;            ///< P2: unique_edges(mesh)

  void number_nodes();
  void gather_rows();
  void choose_cells();
  void build_triangulation(const std::vector<BoundaryCircle>& circles);
  void map_dofs();
  /// Imposes the Dirichlet values on this rank's rows of `x` and gathers
  /// those rows from every rank: every rank then has the same `x`.
  void impose_and_gather(std::vector<double>& x) const;
  /// `solution_vec` from `solution`, through `global_dof`.
  void localise_solution();
  bool is_owned(int dof_index) const {
    return dof_index >= first_row[rank] && dof_index < first_row[rank + 1];
  }
};

// Nodes (the vertices, then for P2 the edges) go to the lowest rank among
// their triangles'; the DoFs are numbered rank by rank.
void FeProblem::Impl::number_nodes() {
  const int size = mpi_size(), nv = mesh.n_vertices();
  std::vector<std::array<int, 3>> tri_edges;
  if (fe.degree == 2) {
    edges = unique_edges(mesh);
    tri_edges = triangle_edges(mesh, edges);
  }
  const std::size_t n_nodes = nv + edges.size();
  std::vector<int> node_owner(n_nodes, size);
  for (int t = 0; t < mesh.n_triangles(); ++t)
    for (int i = 0; i < 3; ++i) {
      int& v = node_owner[mesh.triangles[t][i]];
      v = std::min(v, cell_owner[t]);
      if (fe.degree == 2) {
        int& e = node_owner[nv + tri_edges[t][i]];
        e = std::min(e, cell_owner[t]);
      }
    }
  first_row.assign(size + 1, 0);
  for (const int r : node_owner) first_row[r + 1]++;
  for (int r = 0; r < size; ++r) first_row[r + 1] += first_row[r];
  n_global = first_row[size];
  // Within a rank, in the order the triangles first reach them (as deal.II
  // numbers a serial mesh): rows that meet in a cell are near in memory.
  std::vector<int> next(first_row.begin(), first_row.end() - 1);
  node_dof.assign(n_nodes, -1);
  const auto number = [&](std::size_t k) {
    if (node_dof[k] < 0) node_dof[k] = next[node_owner[k]]++;
  };
  for (int t = 0; t < mesh.n_triangles(); ++t) {
    for (const int v : mesh.triangles[t]) number(v);
    if (fe.degree == 2)
      for (const int e : tri_edges[t]) number(nv + e);
  }
  for (std::size_t k = 0; k < n_nodes; ++k)
    COADAPT_VERIFY(node_dof[k] >= 0, "node ", k, " is on no triangle");
}

// The rank's rows in the global numbering: its own cells' sums from the
// local matrix, plus what the other ranks' cells add to its interface rows
// (only those travel), summed in a fixed order: its own, then by rank.
void FeProblem::Impl::gather_rows() {
  const int first = first_row[rank], n_local = first_row[rank + 1] - first;
  std::vector<int> local_of(n_local, -1);
  std::vector<Triplet> foreign;
  std::size_t nnz = 0;
  for (unsigned i = 0; i < dof.n_dofs(); ++i) {
    const int row = static_cast<int>(global_dof[i]);
    if (is_owned(row)) {
      local_of[row - first] = static_cast<int>(i);
      nnz += matrix.get_row_length(i);
      continue;
    }
    for (auto it = matrix.begin(i); it != matrix.end(i); ++it)
      foreign.push_back({row, static_cast<int>(global_dof[it->column()]), it->value()});
    if (system_rhs[i] != 0) foreign.push_back({row, -1, system_rhs[i]});
  }
  const std::vector<Triplet> received = exchange_triplets(foreign, first_row);
  std::vector<int> start(n_local + 1, 0);
  for (const Triplet& t : received) {
    COADAPT_VERIFY(is_owned(t.row), "row ", t.row, " sent to rank ", rank);
    start[t.row - first + 1]++;
  }
  for (int i = 0; i < n_local; ++i) start[i + 1] += start[i];
  std::vector<Triplet> by_row(received.size());
  {
    std::vector<int> at(start.begin(), start.end() - 1);
    for (const Triplet& t : received) by_row[at[t.row - first]++] = t;
  }
  block.first_row = first;
  CsrMatrix& A = block.rows;
  A.n_rows = n_local;
  A.row_ptr.assign(n_local + 1, 0);
  A.col_idx.clear();
  A.values.clear();
  A.col_idx.reserve(nnz);
  A.values.reserve(nnz);
  rhs.assign(n_local, 0.0);
  std::vector<std::pair<int, double>> row;  // (column, value); column −1: the right-hand side
  for (int r = 0; r < n_local; ++r) {
    const int i = local_of[r];
    COADAPT_VERIFY(i >= 0, "DoF ", first + r, " of rank ", rank, " is on none of its cells");
    row.clear();
    for (auto it = matrix.begin(i); it != matrix.end(i); ++it)
      row.emplace_back(static_cast<int>(global_dof[it->column()]), it->value());
    row.emplace_back(-1, system_rhs[i]);
    for (int k = start[r]; k < start[r + 1]; ++k) row.emplace_back(by_row[k].col, by_row[k].value);
    // Insertion sort: stable (own before received), and a row is short.
    for (std::size_t k = 1; k < row.size(); ++k) {
      const auto e = row[k];
      std::size_t j = k;
      for (; j > 0 && row[j - 1].first > e.first; --j) row[j] = row[j - 1];
      row[j] = e;
    }
    for (std::size_t k = 0; k < row.size();) {
      double sum = 0;
      std::size_t j = k;
      for (; j < row.size() && row[j].first == row[k].first; ++j) sum += row[j].second;
      if (row[k].first < 0) {
        rhs[r] = sum;
      } else {
        A.col_idx.push_back(row[k].first);
        A.values.push_back(sum);
      }
      k = j;
    }
    A.row_ptr[r + 1] = static_cast<int>(A.col_idx.size());
  }
}

void FeProblem::Impl::choose_cells() {
  std::vector<char> touched(mesh.n_vertices(), 0);
  for (int t = 0; t < mesh.n_triangles(); ++t)
    if (cell_owner[t] == rank)
      for (const int v : mesh.triangles[t]) touched[v] = 1;
  for (int t = 0; t < mesh.n_triangles(); ++t) {
    const auto& tri = mesh.triangles[t];
    if (touched[tri[0]] || touched[tri[1]] || touched[tri[2]]) {
      cells.push_back(t);
      owned.push_back(cell_owner[t] == rank ? 1 : 0);
    }
  }
}

void FeProblem::Impl::build_triangulation(const std::vector<BoundaryCircle>& circles) {
  const bool all = !distributed;
  std::vector<int> local(all ? 0 : mesh.n_vertices(), -1);
  if (all) {
    vertex.resize(mesh.n_vertices());
    for (int v = 0; v < mesh.n_vertices(); ++v) vertex[v] = v;
  } else {
    for (const int t : cells)
      for (const int v : mesh.triangles[t])
        if (local[v] < 0) {
          local[v] = static_cast<int>(vertex.size());
          vertex.push_back(v);
        }
  }
  std::vector<Point<2>> points(vertex.size());
  for (std::size_t v = 0; v < vertex.size(); ++v)
    points[v] = Point<2>(mesh.points[vertex[v]][0], mesh.points[vertex[v]][1]);
  const std::size_t n_cells = all ? mesh.n_triangles() : cells.size();
  std::vector<CellData<2>> data(n_cells, CellData<2>(3));
  for (std::size_t c = 0; c < n_cells; ++c) {
    const int t = all ? static_cast<int>(c) : cells[c];
    for (int i = 0; i < 3; ++i) {
      const int v = mesh.triangles[t][i];
      data[c].vertices[i] = static_cast<unsigned>(all ? v : local[v]);
    }
    const int region = mesh.triangle_regions.empty() ? 0 : mesh.triangle_regions[t];
    data[c].material_id = region >= 0 ? static_cast<types::material_id>(region) : 0;
  }
  try {
    tria.create_triangulation(points, data, SubCellData());
  } catch (const ExceptionBase& e) {
    throw InputError(detail::concat("deal.II rejected the mesh: ", dealii_message(e)));
  }
  // Boundary ids from the mesh's markers (deal.II gives every boundary face
  // id 0); a ghost layer's outer faces are no boundary of the domain.
  std::unordered_map<std::uint64_t, int> marker_of;
  marker_of.reserve(mesh.edges.size());
  for (int e = 0; e < mesh.n_edges(); ++e)
    marker_of[edge_key(mesh.edges[e][0], mesh.edges[e][1])] = mesh.edge_markers[e];
  const auto artificial = static_cast<types::boundary_id>(-2);
  for (const auto& cell : tria.active_cell_iterators()) {
    if (!all) cell->set_subdomain_id(owned[cell->active_cell_index()] ? 0 : 1);
    for (const auto f : cell->face_indices()) {
      if (!cell->face(f)->at_boundary()) continue;
      const auto it = marker_of.find(
          edge_key(vertex[cell->face(f)->vertex_index(0)], vertex[cell->face(f)->vertex_index(1)]));
      if (it == marker_of.end()) {
        COADAPT_VERIFY(!all && !owned[cell->active_cell_index()], "boundary face without a marker");
        cell->face(f)->set_boundary_id(artificial);
        continue;
      }
      COADAPT_CHECK(it->second >= 0, "boundary marker ", it->second, " must be >= 0");
      cell->face(f)->set_boundary_id(static_cast<types::boundary_id>(it->second));
      for (const auto& c : circles)
        if (c.marker == it->second)
          cell->face(f)->set_manifold_id(static_cast<types::manifold_id>(c.marker));
    }
  }
  // The mapping's edge midpoints on the circle (the vertices are on it).
  for (const auto& c : circles)
    tria.set_manifold(static_cast<types::manifold_id>(c.marker),
                      SphericalManifold<2>(Point<2>(c.centre[0], c.centre[1])));
}

void FeProblem::Impl::map_dofs() {
  const int nv = mesh.n_vertices();
  global_dof.assign(dof.n_dofs(), numbers::invalid_dof_index);
  for (const auto& cell : dof.active_cell_iterators()) {
    for (const auto i : cell->vertex_indices())
      global_dof[cell->vertex_dof_index(i, 0)] = node_dof[vertex[cell->vertex_index(i)]];
    if (fe.degree == 2)
      for (const auto f : cell->face_indices()) {
        const auto face = cell->face(f);
        const int e =
            edge_index(edges, vertex[face->vertex_index(0)], vertex[face->vertex_index(1)]);
        global_dof[face->dof_index(0)] = node_dof[nv + e];
      }
  }
}

void FeProblem::Impl::impose_and_gather(std::vector<double>& x) const {
  for (const auto& line : constraints.get_lines())
    if (line.entries.empty() && is_owned(static_cast<int>(line.index)))
      x[line.index] = line.inhomogeneity;
  std::vector<int> counts(first_row.size() - 1);
  for (std::size_t r = 0; r < counts.size(); ++r) counts[r] = first_row[r + 1] - first_row[r];
  MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, x.data(), counts.data(), first_row.data(),
                 MPI_DOUBLE, MPI_COMM_WORLD);
}

void FeProblem::Impl::localise_solution() {
  solution_vec.reinit(dof.n_dofs());
  for (unsigned i = 0; i < dof.n_dofs(); ++i) solution_vec[i] = solution[global_dof[i]];
}

FeProblem::FeProblem(const Mesh& mesh, const Problem& problem, const FeOptions& options) {
  COADAPT_CHECK(options.degree == 1 || options.degree == 2,
                "Discretization/degree = ", options.degree, " is not supported (1 or 2)");
  const auto start = Clock::now();
  const auto check = mesh.check();
  COADAPT_CHECK(check.ok, "FE discretisation: invalid mesh: ", check.message);
  problem.check_markers(mesh);
  const auto circles = boundary_circles(problem.spec().domain);
  impl_ = std::make_unique<Impl>(mesh, problem, options.degree, !circles.empty());
  auto& d = *impl_;
  d.distributed = options.distributed && mpi_size() > 1;
  if (d.distributed) {
    d.rank = mpi_rank();
    d.cell_owner = partition_cells(mesh);
    d.number_nodes();
    d.choose_cells();
  }
  d.build_triangulation(circles);
  d.dof.distribute_dofs(d.fe);

  ScalarFunction g([&problem](const Point2& p) { return problem.dirichlet_value(p); });
  std::map<types::boundary_id, const Function<2>*> dirichlet;
  for (const int m : std::set<int>(mesh.edge_markers.begin(), mesh.edge_markers.end()))
    if (problem.is_dirichlet(m)) dirichlet[static_cast<types::boundary_id>(m)] = &g;
  if (d.distributed) {
    d.map_dofs();
    auto& local = d.local_constraints;
    VectorTools::interpolate_boundary_values(d.mapping, d.dof, dirichlet, local);
    local.close();
    for (const auto& line : local.get_lines()) {
      const auto row = d.global_dof[line.index];
      d.constraints.add_line(row);
      d.constraints.set_inhomogeneity(row, line.inhomogeneity);
    }
  } else {
    d.n_global = static_cast<int>(d.dof.n_dofs());
    VectorTools::interpolate_boundary_values(d.mapping, d.dof, dirichlet, d.constraints);
  }
  d.constraints.close();

  // Distributed: the rank's own cells (subdomain 0 of its triangulation).
  DynamicSparsityPattern dsp(d.dof.n_dofs());
  if (d.distributed)
    DoFTools::make_sparsity_pattern(d.dof, dsp, d.local_constraints, false, 0);
  else
    DoFTools::make_sparsity_pattern(d.dof, dsp, d.constraints, false);
  d.sparsity.copy_from(dsp);
  d.setup_s = seconds_since(start);
}

FeProblem::~FeProblem() = default;

FeOptions fe_options_for(int degree, const LinearSolverOptions& solver) {
  FeOptions o;
  o.degree = degree;
  o.distributed = solver.type == SolverType::AmgPcg && solver.distributed && mpi_size() > 1;
  return o;
}

int FeProblem::n_dofs() const { return impl_->n_global; }
int FeProblem::degree() const { return static_cast<int>(impl_->fe.degree); }
double FeProblem::setup_seconds() const { return impl_->setup_s; }
double FeProblem::assemble_seconds() const { return impl_->assemble_s; }

void FeProblem::assemble() {
  auto& d = *impl_;
  const auto start = Clock::now();
  d.matrix.reinit(d.sparsity);
  d.system_rhs.reinit(d.dof.n_dofs());
  const auto& constraints = d.distributed ? d.local_constraints : d.constraints;
  const unsigned p = d.fe.degree;
  const QGaussSimplex<2> quadrature(p + 1);
  const QGauss<1> face_quadrature(p + 1);
  FEValues<2> fv(d.mapping, d.fe, quadrature,
                 update_values | update_gradients | update_quadrature_points | update_JxW_values);
  FEFaceValues<2> ffv(d.mapping, d.fe, face_quadrature,
                      update_values | update_quadrature_points | update_JxW_values);
  const unsigned n = d.fe.n_dofs_per_cell();
  FullMatrix<double> cell_matrix(n, n);
  Vector<double> cell_rhs(n);
  std::vector<types::global_dof_index> dofs(n);
  std::vector<Tensor<1, 2>> k_grad(n);
  const Problem& problem = d.problem;

  for (const auto& cell : d.dof.active_cell_iterators()) {
    if (d.distributed && !d.owned[cell->active_cell_index()]) continue;
    fv.reinit(cell);
    cell_matrix = 0;
    cell_rhs = 0;
    for (unsigned q = 0; q < quadrature.size(); ++q) {
      const Point2 x = to_point2(fv.quadrature_point(q));
      const auto K = problem.diffusion(x);
      const double c = problem.reaction(x);
      const double f = problem.rhs(x);
      const double jxw = fv.JxW(q);
      for (unsigned i = 0; i < n; ++i) {
        const auto& gi = fv.shape_grad(i, q);
        k_grad[i][0] = K[0] * gi[0] + K[1] * gi[1];
        k_grad[i][1] = K[1] * gi[0] + K[2] * gi[1];
      }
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
        const double gn = problem.neumann_value(to_point2(ffv.quadrature_point(q)));
        for (unsigned i = 0; i < n; ++i) cell_rhs(i) += gn * ffv.shape_value(i, q) * ffv.JxW(q);
      }
    }
    cell->get_dof_indices(dofs);
    constraints.distribute_local_to_global(cell_matrix, cell_rhs, dofs, d.matrix, d.system_rhs);
  }

  const unsigned n_rows = d.n_global;
  d.block.n_global = static_cast<int>(n_rows);
  d.block.distributed = d.distributed;
  if (d.distributed) {
    d.gather_rows();
    d.matrix.clear();
    d.system_rhs.reinit(0);
  } else {
    copy_to_csr(d.matrix, d.csr);
    d.block.first_row = 0;
    d.rhs.assign(d.system_rhs.begin(), d.system_rhs.end());
  }
  d.solution.assign(n_rows, 0.0);
  impose_dirichlet(d.constraints, d.solution);
  d.assembled = true;
  d.assemble_s = seconds_since(start);
}

const CsrMatrix& FeProblem::matrix() const {
  COADAPT_VERIFY(impl_->assembled, "assemble() first");
  COADAPT_VERIFY(!impl_->distributed, "a distributed system has no whole matrix: matrix_rows()");
  return impl_->csr;
}
const CsrRowBlock& FeProblem::matrix_rows() const {
  COADAPT_VERIFY(impl_->assembled, "assemble() first");
  return impl_->block;
}
bool FeProblem::is_distributed() const { return impl_->distributed; }

std::vector<int> FeProblem::cell_owners() const {
  if (impl_->distributed) return impl_->cell_owner;
  return std::vector<int>(impl_->mesh.n_triangles(), 0);
}
const std::vector<double>& FeProblem::rhs() const {
  COADAPT_VERIFY(impl_->assembled, "assemble() first");
  return impl_->rhs;
}

SolveReport FeProblem::solve(const LinearSolverOptions& options) {
  COADAPT_VERIFY(impl_->assembled, "assemble() first");
  auto& d = *impl_;
  SolveReport report = solve_copy(options, d.solution);
  set_solution(d.solution);
  return report;
}

SolveReport FeProblem::solve_copy(const LinearSolverOptions& options,
                                  std::vector<double>& x) const {
  const auto& d = *impl_;
  COADAPT_VERIFY(d.assembled, "assemble() first");
  if (!d.distributed) return solve_linear(d.csr, d.rhs, x, options);
  const int n = d.n_global;
  if (static_cast<int>(x.size()) != n) x.assign(n, 0.0);
  const int first = d.block.first_row, n_local = d.csr.n_rows;
  std::vector<double> local(x.begin() + first, x.begin() + first + n_local);
  const SolveReport report = solve_distributed(d.block, d.rhs, local, options);
  std::vector<int> counts(d.first_row.size() - 1);
  for (std::size_t r = 0; r < counts.size(); ++r) counts[r] = d.first_row[r + 1] - d.first_row[r];
  MPI_Allgatherv(local.data(), n_local, MPI_DOUBLE, x.data(), counts.data(), d.first_row.data(),
                 MPI_DOUBLE, MPI_COMM_WORLD);
  return report;
}

void FeProblem::set_solution(const std::vector<double>& x) {
  auto& d = *impl_;
  COADAPT_CHECK(static_cast<int>(x.size()) == d.n_global, "solution has ", x.size(), " values for ",
                d.n_global, " degrees of freedom");
  if (d.distributed) {
    if (&x != &d.solution) d.solution = x;
    d.impose_and_gather(d.solution);
    d.localise_solution();
    return;
  }
  d.solution_vec.reinit(d.dof.n_dofs());
  std::copy(x.begin(), x.end(), d.solution_vec.begin());
  d.constraints.distribute(d.solution_vec);
  d.solution.assign(d.solution_vec.begin(), d.solution_vec.end());
}

const std::vector<double>& FeProblem::solution() const { return impl_->solution; }

namespace {
/// The degree of freedom at each mesh vertex (deal.II keeps coadapt's vertex numbering).
std::vector<types::global_dof_index> vertex_dofs(const DoFHandler<2>& dof, int n_vertices) {
  std::vector<types::global_dof_index> out(n_vertices, numbers::invalid_dof_index);
  for (const auto& cell : dof.active_cell_iterators())
    for (const auto v : cell->vertex_indices())
      out[cell->vertex_index(v)] = cell->vertex_dof_index(v, 0);
  return out;
}
}  // namespace

std::vector<int> FeProblem::node_dofs() const {
  const auto& d = *impl_;
  if (d.distributed) return d.node_dof;
  const auto v = vertex_dofs(d.dof, d.mesh.n_vertices());
  std::vector<int> out(v.begin(), v.end());
  if (d.fe.degree == 2) {
    const auto edges = unique_edges(d.mesh);
    const std::size_t nv = out.size();
    out.resize(nv + edges.size(), -1);
    for (const auto& cell : d.dof.active_cell_iterators())
      for (const auto f : cell->face_indices()) {
        const auto face = cell->face(f);
        const int e = edge_index(edges, static_cast<int>(face->vertex_index(0)),
                                 static_cast<int>(face->vertex_index(1)));
        out[nv + e] = static_cast<int>(face->dof_index(0));
      }
  }
  return out;
}

std::vector<double> FeProblem::vertex_values() const {
  const auto& d = *impl_;
  COADAPT_VERIFY(d.solution_vec.size() == d.dof.n_dofs(), "solve() first");
  if (d.distributed) {
    std::vector<double> out(d.mesh.n_vertices());
    for (std::size_t a = 0; a < out.size(); ++a) out[a] = d.solution[d.node_dof[a]];
    return out;
  }
  const auto dofs = vertex_dofs(d.dof, d.mesh.n_vertices());
  std::vector<double> out(dofs.size());
  for (std::size_t a = 0; a < dofs.size(); ++a) {
    COADAPT_VERIFY(dofs[a] != numbers::invalid_dof_index, "vertex ", a,
                   " without a degree of freedom");
    out[a] = d.solution_vec[dofs[a]];
  }
  return out;
}

NodalField FeProblem::nodal_field() const {
  const auto& d = *impl_;
  NodalField f;
  f.degree = static_cast<int>(d.fe.degree);
  f.vertex_values = vertex_values();
  if (f.degree == 2) {  // `solution` holds every DoF in either numbering
    const auto dofs = node_dofs();
    const std::size_t nv = f.vertex_values.size();
    f.edge_values.resize(dofs.size() - nv);
    for (std::size_t e = 0; e < f.edge_values.size(); ++e)
      f.edge_values[e] = d.solution[dofs[nv + e]];
  }
  return f;
}

void FeProblem::set_initial_guess(const std::function<double(const Point2&)>& f) {
  auto& d = *impl_;
  COADAPT_VERIFY(d.assembled, "assemble() first");
  // f once per degree of freedom at its support point (the vertices; for P2
  // also the edge midpoints: straight edges), the vertices in mesh order (a
  // locality order: point location by walking from the previous point is
  // short). VectorTools::interpolate evaluated f at every cell's support
  // points through FEValues: 6× per vertex, and the whole warm start cost
  // as much as the AMG solve it shortened (smooth-aniso, 32k vertices).
  const int nv = d.mesh.n_vertices();
  if (d.distributed) {
    std::vector<double> v(d.n_global, 0.0);
    for (int a = 0; a < nv; ++a) v[d.node_dof[a]] = f(d.mesh.points[a]);
    for (std::size_t e = 0; e < d.edges.size(); ++e) {
      const auto& p = d.mesh.points[d.edges[e][0]];
      const auto& q = d.mesh.points[d.edges[e][1]];
      v[d.node_dof[nv + e]] = f({0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])});
    }
    impose_dirichlet(d.constraints, v);  // this rank's rows: the ones its solve starts from
    d.solution = std::move(v);
    return;
  }
  const auto vertex_dof = vertex_dofs(d.dof, nv);
  std::vector<double> v(d.dof.n_dofs(), 0.0);
  for (int a = 0; a < nv; ++a) {
    COADAPT_VERIFY(vertex_dof[a] != numbers::invalid_dof_index, "vertex ", a,
                   " without a degree of freedom");
    v[vertex_dof[a]] = f(d.mesh.points[a]);
  }
  if (d.fe.degree == 2) {
    std::vector<char> done(d.dof.n_dofs(), 0);
    for (const auto& cell : d.dof.active_cell_iterators())
      for (const auto e : cell->face_indices()) {
        const auto face = cell->face(e);
        const auto k = face->dof_index(0);
        if (done[k]) continue;
        done[k] = 1;
        const auto& p = d.mesh.points[face->vertex_index(0)];
        const auto& q = d.mesh.points[face->vertex_index(1)];
        v[k] = f({0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])});
      }
  }
  impose_dirichlet(d.constraints, v);
  d.solution = std::move(v);
}

ErrorNorms FeProblem::errors() const {
  const auto& d = *impl_;
  COADAPT_CHECK(d.problem.has_exact_solution(), "error norms need an exact solution");
  COADAPT_VERIFY(d.solution_vec.size() == d.dof.n_dofs(), "solve() first");
  // Exact to degree 2p + 3: the squared error of a smooth u against a degree-p
  // u_h needs no more (P1: 7 points, P2: 15).
  const QWitherdenVincentSimplex<2> quadrature(d.fe.degree + 2);
  FEValues<2> fv(d.mapping, d.fe, quadrature,
                 update_values | update_gradients | update_quadrature_points | update_JxW_values);
  std::vector<double> values(quadrature.size());
  std::vector<Tensor<1, 2>> grads(quadrature.size());
  ErrorNorms out;
  out.cell_L2_squared.assign(d.mesh.n_triangles(), 0.0);
  out.cell_H1_squared.assign(d.mesh.n_triangles(), 0.0);
  double l2 = 0, h1 = 0, en = 0;
  for (const auto& cell : d.dof.active_cell_iterators()) {
    const unsigned c = cell->active_cell_index();
    if (d.distributed && !d.owned[c]) continue;
    const unsigned t = d.distributed ? d.cells[c] : c;
    fv.reinit(cell);
    fv.get_function_values(d.solution_vec, values);
    fv.get_function_gradients(d.solution_vec, grads);
    double cl2 = 0, ch1 = 0;
    for (unsigned q = 0; q < quadrature.size(); ++q) {
      const Point2 x = to_point2(fv.quadrature_point(q));
      const double e = d.problem.exact_solution(x) - values[q];
      const auto g = d.problem.exact_gradient(x);
      const double ex = g[0] - grads[q][0], ey = g[1] - grads[q][1];
      cl2 += e * e * fv.JxW(q);
      ch1 += (ex * ex + ey * ey) * fv.JxW(q);
      const auto K = d.problem.diffusion(x);
      en += (K[0] * ex * ex + 2 * K[1] * ex * ey + K[2] * ey * ey) * fv.JxW(q);
    }
    out.cell_L2_squared[t] = cl2;
    out.cell_H1_squared[t] = ch1;
    l2 += cl2;
    h1 += ch1;
  }
  if (d.distributed) {  // each rank integrated its own cells
    double sums[3] = {l2, h1, en};
    MPI_Allreduce(MPI_IN_PLACE, sums, 3, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    l2 = sums[0];
    h1 = sums[1];
    en = sums[2];
    for (auto* cells : {&out.cell_L2_squared, &out.cell_H1_squared})
      MPI_Allreduce(MPI_IN_PLACE, cells->data(), static_cast<int>(cells->size()), MPI_DOUBLE,
                    MPI_SUM, MPI_COMM_WORLD);
  }
  out.L2 = std::sqrt(l2);
  out.H1 = std::sqrt(h1);
  out.energy = std::sqrt(std::max(en, 0.0));
  return out;
}

void FeProblem::write_vtu(const std::string& path,
                          const std::map<std::string, std::vector<double>>& cell_fields) const {
  const auto& d = *impl_;
  COADAPT_VERIFY(d.solution_vec.size() == d.dof.n_dofs(), "solve() first");
  DataOut<2> out;
  out.attach_dof_handler(d.dof);
  out.add_data_vector(d.solution_vec, "u");
  Vector<double> exact, error;
  if (d.problem.has_exact_solution()) {
    exact.reinit(d.dof.n_dofs());
    ScalarFunction u([&](const Point2& p) { return d.problem.exact_solution(p); });
    VectorTools::interpolate(d.mapping, d.dof, u, exact);
    error = d.solution_vec;
    error -= exact;
    out.add_data_vector(exact, "u_exact");
    out.add_data_vector(error, "u_h_minus_u_exact");
  }
  std::vector<Vector<double>> fields;
  fields.reserve(cell_fields.size() + 1);
  std::vector<std::string> names;
  const auto n_cells = static_cast<std::size_t>(d.mesh.n_triangles());
  for (const auto& [name, values] : cell_fields) {
    COADAPT_VERIFY(values.size() == n_cells, "cell field '", name, "' has ", values.size(),
                   " values for ", n_cells, " cells");
    if (d.distributed) {
      fields.emplace_back(d.tria.n_active_cells());
      for (unsigned c = 0; c < d.tria.n_active_cells(); ++c) fields.back()[c] = values[d.cells[c]];
    } else {
      fields.emplace_back(values.begin(), values.end());
    }
    names.push_back(name);
  }
  Vector<double> region(d.tria.n_active_cells());
  for (const auto& cell : d.tria.active_cell_iterators())
    region[cell->active_cell_index()] = cell->material_id();
  for (std::size_t i = 0; i < fields.size(); ++i)
    out.add_data_vector(fields[i], names[i], DataOut<2>::type_cell_data);
  out.add_data_vector(region, "region", DataOut<2>::type_cell_data);
  if (d.distributed)  // a rank writes its own cells, not its ghosts
    out.set_cell_selection([](const Triangulation<2>::cell_iterator& cell) {
      return cell->is_active() && cell->subdomain_id() == 0;
    });
  out.build_patches(d.mapping, d.fe.degree);
  // zlib at its best compression costs more than the solve on large meshes.
  DataOutBase::VtkFlags flags;
  flags.compression_level = DataOutBase::VtkFlags::best_speed;
  out.set_flags(flags);
  if (!d.distributed) {
    write_file_atomically(path, [&](std::ostream& os) { out.write_vtu(os); });
    return;
  }
  // Not a structured binding: clang's C++17 cannot capture one in the lambda below.
  const auto vtu = parallel_vtu_names(path, mpi_size());
  const std::string& stem = vtu.first;
  const std::vector<std::string>& pieces = vtu.second;
  namespace fs = std::filesystem;
  write_file_atomically((fs::path(path).parent_path() / pieces[d.rank]).string(),
                        [&](std::ostream& os) { out.write_vtu(os); });
  MPI_Barrier(MPI_COMM_WORLD);  // the record names pieces that exist
  if (d.rank == 0)
    write_file_atomically(stem + ".pvtu",
                          [&](std::ostream& os) { out.write_pvtu_record(os, pieces); });
}

}  // namespace coadapt
