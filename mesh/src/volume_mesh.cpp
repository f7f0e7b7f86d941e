#include "coadapt/mesh/volume_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "bucket_sort.hpp"
#include "coadapt/common/error.hpp"

namespace coadapt {

namespace {

std::string point_str(const Point3& p) {
  return detail::concat("(", p[0], ", ", p[1], ", ", p[2], ")");
}

template <std::size_t N>
std::array<int, N> sorted(std::array<int, N> a) {
  std::sort(a.begin(), a.end());
  return a;
}

/// Parity of the permutation taking `a` to sorted order (0 even, 1 odd).
int parity3(const std::array<int, 3>& a) {
  int inversions = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) inversions += a[i] > a[j];
  return inversions & 1;
}

/// Index-range and duplicate checks shared by tetrahedra and triangles.
template <std::size_t N>
std::string check_elements(const std::vector<std::array<int, N>>& elements, int nv,
                           const char* name, const char* plural, std::vector<char>& used) {
  for (std::size_t e = 0; e < elements.size(); ++e) {
    const auto& el = elements[e];
    for (const int v : el) {
      if (v < 0 || v >= nv)
        return detail::concat(name, " ", e, " references vertex ", v, " outside [0, ", nv, ")");
      used[v] = 1;
    }
    const auto s = sorted(el);
    for (std::size_t i = 1; i < N; ++i)
      if (s[i] == s[i - 1]) return detail::concat(name, " ", e, " repeats vertex ", s[i]);
  }
  std::vector<std::pair<std::array<int, N>, std::size_t>> keys(elements.size());
  for (std::size_t e = 0; e < elements.size(); ++e) keys[e] = {sorted(elements[e]), e};
  using Key = std::pair<std::array<int, N>, std::size_t>;
  detail::bucket_sort(
      keys, static_cast<std::size_t>(nv),
      [](const Key& k) { return static_cast<std::size_t>(k.first[0]); },
      [](const Key& x, const Key& y) { return x.first < y.first; });
  for (std::size_t i = 1; i < keys.size(); ++i)
    if (keys[i].first == keys[i - 1].first)
      return detail::concat(plural, " ", keys[i - 1].second, " and ", keys[i].second,
                            " are duplicates");
  return {};
}

}  // namespace

MeshCheck VolumeMesh::check() const {
  auto fail = [](std::string m) { return MeshCheck{false, std::move(m)}; };
  const int nv = n_vertices();
  if (vertex_refs.size() != points.size())
    return fail(
        detail::concat("vertex_refs has ", vertex_refs.size(), " entries for ", nv, " vertices"));
  if (tetrahedron_regions.size() != tetrahedra.size())
    return fail(detail::concat("tetrahedron_regions has ", tetrahedron_regions.size(),
                               " entries for ", tetrahedra.size(), " tetrahedra"));
  if (triangle_markers.size() != triangles.size())
    return fail(detail::concat("triangle_markers has ", triangle_markers.size(), " entries for ",
                               triangles.size(), " triangles"));
  if (edge_markers.size() != edges.size())
    return fail(detail::concat("edge_markers has ", edge_markers.size(), " entries for ",
                               edges.size(), " edges"));
  if (tetrahedra.empty() && triangles.empty()) return fail("the mesh has no elements");
  for (int v = 0; v < nv; ++v)
    for (const double c : points[v])
      if (!std::isfinite(c))
        return fail(
            detail::concat("vertex ", v, " has a non-finite coordinate ", point_str(points[v])));

  std::vector<char> used(nv, 0);
  for (const std::string& m : {check_elements(tetrahedra, nv, "tetrahedron", "tetrahedra", used),
                               check_elements(triangles, nv, "triangle", "triangles", used)})
    if (!m.empty()) return fail(m);
  for (std::size_t e = 0; e < edges.size(); ++e)
    for (const int v : edges[e])
      if (v < 0 || v >= nv || edges[e][0] == edges[e][1])
        return fail(detail::concat("edge ", e, " (", edges[e][0], ", ", edges[e][1],
                                   ") is not an edge between two vertices of [0, ", nv, ")"));
  for (const int c : corners)
    if (c < 0 || c >= nv) return fail(detail::concat("corner ", c, " outside [0, ", nv, ")"));
  for (int v = 0; v < nv; ++v)
    if (!used[v]) return fail(detail::concat("vertex ", v, " is not used by any element"));

  for (int t = 0; t < n_tetrahedra(); ++t) {
    const auto& k = tetrahedra[t];
    const int o = orient3d(points[k[0]], points[k[1]], points[k[2]], points[k[3]]);
    if (o == 0)
      return fail(detail::concat("tetrahedron ", t, " is degenerate (coplanar vertices ", k[0],
                                 ", ", k[1], ", ", k[2], ", ", k[3], " at ",
                                 point_str(points[k[0]]), ")"));
    if (o < 0)
      return fail(detail::concat("tetrahedron ", t, " is inverted (negative volume, vertices ",
                                 k[0], ", ", k[1], ", ", k[2], ", ", k[3], " at ",
                                 point_str(points[k[0]]), ")"));
  }
  for (int f = 0; f < n_triangles(); ++f) {
    const auto& t = triangles[f];
    if (collinear3d(points[t[0]], points[t[1]], points[t[2]]))
      return fail(detail::concat("triangle ", f, " is degenerate (collinear vertices ", t[0], ", ",
                                 t[1], ", ", t[2], " at ", point_str(points[t[0]]), ")"));
  }

  // Edge use of a triangle set: at most `limit` triangles per edge (exactly
  // `limit` when `exact`).
  const auto edge_use = [&](const std::vector<std::array<int, 3>>& faces, bool exact,
                            const char* what) -> std::string {
    // A sorted list, not a map: no allocation per edge on large surfaces.
    std::vector<std::array<int, 2>> edges;
    edges.reserve(3 * faces.size());
    for (const auto& t : faces)
      for (int i = 0; i < 3; ++i) {
        const int a = t[i], b = t[(i + 1) % 3];
        edges.push_back({std::min(a, b), std::max(a, b)});
      }
    detail::bucket_sort(
        edges, static_cast<std::size_t>(nv),
        [](const std::array<int, 2>& e) { return static_cast<std::size_t>(e[0]); },
        [](const std::array<int, 2>& x, const std::array<int, 2>& y) { return x[1] < y[1]; });
    for (std::size_t i = 0, j = 0; i < edges.size(); i = j) {
      while (j < edges.size() && edges[j] == edges[i]) ++j;
      const std::size_t n = j - i;
      if (n > 2 || (exact && n != 2))
        return detail::concat(
            "edge (", edges[i][0], ", ", edges[i][1], ") has ", n, " ", what,
            exact && n < 2 ? " (the boundary is not closed)" : " (non-manifold edge)");
    }
    return {};
  };

  if (!tetrahedra.empty()) {
    // Faces: (sorted vertices) -> (tetrahedron, parity of its orientation).
    std::vector<std::pair<std::array<int, 3>, std::pair<int, int>>> faces;
    faces.reserve(4 * tetrahedra.size());
    static constexpr int local[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
    for (int t = 0; t < n_tetrahedra(); ++t)
      for (const auto& l : local) {
        const std::array<int, 3> f{tetrahedra[t][l[0]], tetrahedra[t][l[1]], tetrahedra[t][l[2]]};
        faces.push_back({sorted(f), {t, parity3(f)}});
      }
    std::sort(faces.begin(), faces.end());
    std::vector<std::array<int, 3>> boundary;
    std::vector<std::array<int, 3>> all_faces;
    for (std::size_t i = 0; i < faces.size();) {
      std::size_t j = i;
      while (j < faces.size() && faces[j].first == faces[i].first) ++j;
      const auto& f = faces[i].first;
      if (j - i > 2)
        return fail(detail::concat("face (", f[0], ", ", f[1], ", ", f[2], ") is shared by ", j - i,
                                   " tetrahedra (non-manifold)"));
      if (j - i == 2 && faces[i].second.second == faces[i + 1].second.second)
        return fail(detail::concat("tetrahedra ", faces[i].second.first, " and ",
                                   faces[i + 1].second.first, " overlap across face (", f[0], ", ",
                                   f[1], ", ", f[2], ") (inconsistent orientation)"));
      if (j - i == 1) boundary.push_back(f);
      all_faces.push_back(f);
      i = j;
    }
    for (int f = 0; f < n_triangles(); ++f)
      if (!std::binary_search(all_faces.begin(), all_faces.end(), sorted(triangles[f])))
        return fail(detail::concat("triangle ", f, " (", triangles[f][0], ", ", triangles[f][1],
                                   ", ", triangles[f][2], ") is not a face of any tetrahedron"));
    const std::string m = edge_use(boundary, true, "boundary faces");
    if (!m.empty()) return fail(m);
  } else {
    const std::string m = edge_use(triangles, false, "triangles");
    if (!m.empty()) return fail(m);
  }
  return {};
}

void VolumeMesh::validate(const std::string& what) const {
  const auto c = check();
  COADAPT_CHECK(c.ok, what, ": invalid mesh: ", c.message);
}

double VolumeMesh::volume() const {
  double v = 0;
  for (const auto& k : tetrahedra) {
    const auto& a = points[k[0]];
    double d[3][3];
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 3; ++c) d[i][c] = points[k[i + 1]][c] - a[c];
    v += (d[0][0] * (d[1][1] * d[2][2] - d[1][2] * d[2][1]) -
          d[0][1] * (d[1][0] * d[2][2] - d[1][2] * d[2][0]) +
          d[0][2] * (d[1][0] * d[2][1] - d[1][1] * d[2][0])) /
         6.0;
  }
  return v;
}

}  // namespace coadapt
