#pragma once
/// \file mesh_svg.hpp
/// A mesh drawn as SVG, of bounded size whatever the mesh.

#include <string>
#include <vector>

#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt {

/// The mesh drawn to scale, triangles coloured by `cell_values` (one per
/// triangle, from red at 0 to green at 1, e.g. the quality) when given.
/// Up to `max_vector_triangles` triangles are drawn as SVG polygons; a larger
/// mesh is rasterised (an indexed-colour PNG of at most 1600 pixels a side,
/// embedded in the SVG, with the boundary drawn as vectors on top), so that
/// the file stays under about 5 MB.
std::string mesh_svg(const Mesh& mesh, const std::vector<double>& cell_values = {},
                     int max_vector_triangles = 40000);

/// The cut of a tetrahedral mesh by the plane x[axis] = at, as a planar mesh
/// in the other two coordinates (in order): one triangle or two per cut
/// tetrahedron, its value in `cut_values` (from `cell_values`, one per
/// tetrahedron, when given), and the cut boundary triangles as marked edges.
/// A vertex exactly on the plane counts as above it.
Mesh volume_cut(const VolumeMesh& mesh, int axis, double at,
                const std::vector<double>& cell_values = {},
                std::vector<double>* cut_values = nullptr);

/// `mesh_svg` of the cut by the middle plane of the bounding box normal to
/// z (offset by 10⁻⁶ of the extent, off the planes of a structured grid),
/// coloured by `cell_values` (one per tetrahedron, red 0 to green 1).
std::string volume_cut_svg(const VolumeMesh& mesh, const std::vector<double>& cell_values = {});

}  // namespace coadapt
