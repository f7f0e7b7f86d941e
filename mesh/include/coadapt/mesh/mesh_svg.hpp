#pragma once
/// \file mesh_svg.hpp
/// A mesh drawn as SVG, of bounded size whatever the mesh.

#include <string>
#include <vector>

#include "coadapt/mesh/mesh.hpp"

namespace coadapt {

/// The mesh drawn to scale, triangles coloured by `cell_values` (one per
/// triangle, from red at 0 to green at 1, e.g. the quality) when given.
/// Up to `max_vector_triangles` triangles are drawn as SVG polygons; a larger
/// mesh is rasterised (an indexed-colour PNG of at most 1600 pixels a side,
/// embedded in the SVG, with the boundary drawn as vectors on top), so that
/// the file stays under about 5 MB.
std::string mesh_svg(const Mesh& mesh, const std::vector<double>& cell_values = {},
                     int max_vector_triangles = 40000);

}  // namespace coadapt
