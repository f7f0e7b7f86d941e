#pragma once
// Steps shared by the mesh readers of every format. Private to coadapt::mesh.

#include <string>
#include <vector>

#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt::detail {

/// Appends every edge with one triangle as a marked edge of `marker`.
void derive_boundary_edges(Mesh& mesh, int marker);

/// After a reader filled points, triangles (+ regions) and, when
/// `has_edges`, the marked edges: reorients a wholly clockwise mesh, derives
/// missing boundary edges (marker 1) and classifies vertices (`required`
/// become corners). Indices are checked; the caller validates.
void finish_planar_mesh(Mesh& mesh, const std::vector<int>& required, bool has_edges,
                        double ridge_angle, const std::string& what);

/// Swaps two vertices of every tetrahedron when all are negatively oriented
/// (another tool's convention); mixed orientations are left for `check()`.
void reorient_if_all_negative(VolumeMesh& mesh);

/// "%.17g": enough digits for an exact round trip of a double.
void put_double(std::ostream& out, double v);

}  // namespace coadapt::detail

namespace coadapt::detail {
/// 3 when a Gmsh file has tetrahedra or a node off z = 0, else 2.
int gmsh_dimension(const std::string& path);
}  // namespace coadapt::detail
