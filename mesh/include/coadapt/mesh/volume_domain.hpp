#pragma once
/// \file volume_domain.hpp
/// 3D domains of problem files — `box(x0,x1,y0,y1,z0,z1)`, `ball(cx,cy,cz,r)`,
/// a closed surface file meshed by `tetmesh`, or a tetrahedral mesh file —
/// their initial tetrahedral meshes, and the regular 1→8 refinement that
/// the uniform convergence studies use.

#include <optional>
#include <string>

#include "coadapt/mesh/tetmesh.hpp"
#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt {

/// True when `spec` names a 3D domain: `box(...)`, `ball(...)`, an `.off` or
/// `.stl` surface, or a `.mesh`/`.msh` file of dimension 3 (relative paths
/// from `base_dir`). Reads at most the file's header.
bool is_volume_domain(const std::string& spec, const std::string& base_dir = ".");

/// A sphere on which boundary faces of `marker` lie (the built-in ball):
/// points placed on them are projected onto it, and the finite elements map
/// their faces onto it.
struct BoundarySphere {
  Point3 centre{};
  double radius = 1;
  int marker = 1;
};

/// The sphere of a `ball(...)` specification; none for the other domains.
std::optional<BoundarySphere> boundary_sphere(const std::string& spec);

/// Checks a 3D domain specification without meshing it: the numbers of
/// `box`/`ball` (a positive extent), the file's existence for the others.
/// Throws `InputError` naming the fault.
void check_volume_domain(const std::string& spec, const std::string& base_dir = ".");

/// Structured mesh of [x0,x1]×[y0,y1]×[z0,z1]: nx × ny × nz cubes, each cut
/// into 6 tetrahedra around its main diagonal (Kuhn's subdivision, conforming
/// across cubes). Boundary markers: 1 x = x0, 2 x = x1, 3 y = y0, 4 y = y1,
/// 5 z = z0, 6 z = z1. Region 0.
VolumeMesh structured_box(int nx, int ny, int nz, const std::array<double, 6>& box);

/// The icosahedron subdivided `level` times, its vertices on the sphere of
/// `centre` and `radius`, outward oriented, every triangle of reference `ref`.
Surface icosphere(const Point3& centre, double radius, int level, int ref = 1);

/// The initial tetrahedral mesh of a 3D domain with edges of about `size`:
/// `box` structured (cubes of edge ≤ size), `ball` and surface files meshed
/// by `tetmesh` (conforming, CVDT) to that size, `.mesh`/`.msh` tetrahedral
/// meshes read as they are. The result passes `VolumeMesh::check`.
/// \throws InputError naming `spec` and the fault.
VolumeMesh initial_volume_mesh(const std::string& spec, const std::string& base_dir, double size);

/// Regular refinement: every tetrahedron into 8 (4 corners and the inner
/// octahedron cut along its shortest diagonal, Bey's rule: the shape classes
/// stay bounded under repetition), every boundary triangle into 4 with its
/// marker. Midpoints of faces of `sphere`'s marker are projected onto it.
VolumeMesh refine_uniform(const VolumeMesh& mesh,
                          const std::optional<BoundarySphere>& sphere = std::nullopt);

}  // namespace coadapt
