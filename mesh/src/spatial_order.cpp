// Cache-friendly numbering: vertices along a Hilbert curve (CGAL; split at
// the middle of the box, no median selection: as local, faster), triangles
// by their lowest vertex. DoF numbering in the FE layer follows the triangle
// order, so this is what makes AMG set-up and assembly memory-local.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Spatial_sort_traits_adapter_2.h>
#include <CGAL/hilbert_sort.h>
#include <CGAL/property_map.h>

#include <algorithm>
#include <numeric>

#include "coadapt/mesh/mesh.hpp"

namespace coadapt {

std::vector<int> reorder_for_locality(Mesh& mesh) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  const int nv = mesh.n_vertices();
  std::vector<K::Point_2> pts(nv);
  for (int v = 0; v < nv; ++v) pts[v] = K::Point_2(mesh.points[v][0], mesh.points[v][1]);
  std::vector<std::size_t> order(nv);
  std::iota(order.begin(), order.end(), 0);
  using Pmap = CGAL::Pointer_property_map<K::Point_2>::type;
  using Traits = CGAL::Spatial_sort_traits_adapter_2<K, Pmap>;
  CGAL::hilbert_sort(order.begin(), order.end(), Traits(CGAL::make_property_map(pts)),
                     CGAL::Hilbert_sort_middle_policy());

  std::vector<int> new_index(nv);
  for (int i = 0; i < nv; ++i) new_index[order[i]] = i;
  Mesh out;
  out.points.resize(nv);
  out.vertex_kinds.resize(nv);
  out.vertex_markers.resize(nv);
  for (int i = 0; i < nv; ++i) {
    out.points[i] = mesh.points[order[i]];
    out.vertex_kinds[i] = mesh.vertex_kinds[order[i]];
    out.vertex_markers[i] = mesh.vertex_markers[order[i]];
  }
  mesh.ensure_regions();
  // Triangles in lexicographic order of (rotated vertex triple, region):
  // bucketed by the lowest vertex (linear), each small bucket sorted.
  const std::size_t nt = mesh.triangles.size();
  std::vector<std::pair<std::array<int, 3>, int>> tris(nt);
  std::vector<int> first(nv + 1, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    auto tri = mesh.triangles[t];
    for (auto& v : tri) v = new_index[v];
    // Rotate (orientation kept) so that the lowest vertex comes first.
    const auto lowest = std::min_element(tri.begin(), tri.end()) - tri.begin();
    std::rotate(tri.begin(), tri.begin() + lowest, tri.end());
    tris[t] = {tri, mesh.triangle_regions[t]};
    ++first[tri[0] + 1];
  }
  for (int v = 0; v < nv; ++v) first[v + 1] += first[v];
  out.triangles.resize(nt);
  out.triangle_regions.resize(nt);
  {
    std::vector<std::pair<std::array<int, 3>, int>> sorted(nt);
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (const auto& t : tris) sorted[fill[t.first[0]]++] = t;
    for (int v = 0; v < nv; ++v)
      std::sort(sorted.begin() + first[v], sorted.begin() + first[v + 1]);
    for (std::size_t t = 0; t < nt; ++t) {
      out.triangles[t] = sorted[t].first;
      out.triangle_regions[t] = sorted[t].second;
    }
  }
  std::vector<std::pair<std::array<int, 2>, int>> edges(mesh.edges.size());
  for (std::size_t e = 0; e < edges.size(); ++e)
    edges[e] = {{new_index[mesh.edges[e][0]], new_index[mesh.edges[e][1]]}, mesh.edge_markers[e]};
  std::sort(edges.begin(), edges.end());
  for (const auto& [e, m] : edges) {
    out.edges.push_back(e);
    out.edge_markers.push_back(m);
  }
  mesh = std::move(out);
  return new_index;
}

}  // namespace coadapt
