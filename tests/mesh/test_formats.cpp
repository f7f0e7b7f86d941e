// Mesh formats beyond the 2D medit basics: Gmsh .msh through libgmsh, medit
// 3D meshes and metrics in MMG's tensor order, VTU, the extension dispatch,
// cross-reading (files coadapt writes opened by gmsh's own readers), and the
// validation of 3D meshes.
#include <gmsh.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/volume_mesh.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace coadapt;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A 2D mesh with two regions, four boundary markers, an interface and corners.
Mesh two_region_mesh() {
  Mesh m = structured_rectangle(6, 4, 0, 3, 0, 2);
  m.triangle_regions.assign(m.n_triangles(), 0);
  for (int t = 0; t < m.n_triangles(); ++t) {
    const auto& tri = m.triangles[t];
    const double cx = (m.points[tri[0]][0] + m.points[tri[1]][0] + m.points[tri[2]][0]) / 3;
    m.triangle_regions[t] = cx < 1.5 ? 1 : 2;
  }
  m.validate();
  return m;
}

void expect_same(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.triangle_regions, b.triangle_regions);
  // Edge order may differ between formats: compare as sorted (edge, marker) sets.
  auto edges = [](const Mesh& m) {
    std::vector<std::pair<std::array<int, 2>, int>> e;
    for (int i = 0; i < m.n_edges(); ++i) {
      auto ed = m.edges[i];
      if (ed[0] > ed[1]) std::swap(ed[0], ed[1]);
      e.push_back({ed, m.edge_markers[i]});
    }
    std::sort(e.begin(), e.end());
    return e;
  };
  EXPECT_EQ(edges(a), edges(b));
  EXPECT_EQ(a.vertex_kinds, b.vertex_kinds);
}

/// The unit cube cut into n³ cubes of six Kuhn tetrahedra each (conforming),
/// boundary faces marked 1..6 (x=0, x=1, y=0, y=1, z=0, z=1), corners at the
/// eight cube corners, region 1 for x < 0.5 and 2 beyond.
VolumeMesh kuhn_cube(int n) {
  VolumeMesh m;
  const auto id = [n](int i, int j, int k) { return (k * (n + 1) + j) * (n + 1) + i; };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        m.points.push_back({double(i) / n, double(j) / n, double(k) / n});
  m.vertex_refs.assign(m.points.size(), 0);
  // Kuhn: the six monotone paths from corner 000 to 111.
  static constexpr int paths[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                      {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& p : paths) {
          int c[3] = {i, j, k};
          std::array<int, 4> t{};
          t[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[p[s]];
            t[s + 1] = id(c[0], c[1], c[2]);
          }
          if (orient3d(m.points[t[0]], m.points[t[1]], m.points[t[2]], m.points[t[3]]) < 0)
            std::swap(t[2], t[3]);
          m.tetrahedra.push_back(t);
          m.tetrahedron_regions.push_back(i < n / 2 ? 1 : 2);
        }
  // Boundary faces: the faces with one tetrahedron, marked by their plane.
  std::map<std::array<int, 3>, std::pair<int, std::array<int, 3>>> faces;
  static constexpr int local[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (const auto& t : m.tetrahedra)
    for (const auto& l : local) {
      std::array<int, 3> f{t[l[0]], t[l[1]], t[l[2]]}, s = f;
      std::sort(s.begin(), s.end());
      auto& e = faces[s];
      ++e.first;
      e.second = f;
    }
  for (const auto& [s, e] : faces) {
    if (e.first != 1) continue;
    const auto& a = m.points[s[0]];
    const auto& b = m.points[s[1]];
    const auto& c = m.points[s[2]];
    int marker = 0;
    for (int d = 0; d < 3 && !marker; ++d)
      if (a[d] == b[d] && b[d] == c[d]) marker = 2 * d + (a[d] == 0 ? 1 : 2);
    m.triangles.push_back(e.second);
    m.triangle_markers.push_back(marker);
  }
  for (int c = 0; c < 8; ++c)
    m.corners.push_back(id((c & 1) * n, ((c >> 1) & 1) * n, ((c >> 2) & 1) * n));
  std::sort(m.corners.begin(), m.corners.end());
  m.edges.push_back({id(0, 0, 0), id(1, 0, 0)});
  m.edge_markers.push_back(7);
  return m;
}

void expect_same(const VolumeMesh& a, const VolumeMesh& b) {
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.tetrahedra, b.tetrahedra);
  EXPECT_EQ(a.tetrahedron_regions, b.tetrahedron_regions);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.triangle_markers, b.triangle_markers);
  EXPECT_EQ(a.edges, b.edges);
  EXPECT_EQ(a.edge_markers, b.edge_markers);
  EXPECT_EQ(a.corners, b.corners);
}

}  // namespace

TEST(Formats, GmshRoundTrip2D) {
  const auto dir = test::temp_dir();
  const Mesh m = two_region_mesh();
  const std::string msh = (dir / "m.msh").string();
  write_gmsh_mesh(m, msh);
  EXPECT_EQ(slurp(msh).rfind("$MeshFormat\n4.1 0 8", 0), 0u) << "Gmsh 4.1 ASCII";
  const Mesh back = read_gmsh_mesh(msh);
  expect_same(m, back);
  // Through the dispatch and into medit: byte-identical with a direct medit write.
  write_mesh(back, (dir / "via.mesh").string());
  write_medit_mesh(m, (dir / "direct.mesh").string());
  EXPECT_EQ(slurp(dir / "via.mesh"), slurp(dir / "direct.mesh"));
  EXPECT_EQ(mesh_file_dimension(msh), 2);
  // A second write of the read-back mesh gives the same file (determinism).
  write_gmsh_mesh(back, (dir / "again.msh").string());
  EXPECT_EQ(slurp(msh), slurp(dir / "again.msh"));
}

TEST(Formats, GmshReadsWhatCoadaptWritesInMedit) {
  // coadapt's medit reader opens the .mesh gmsh writes (Dimension 3, z = 0).
  // (The other way round works in 3D, below; gmsh 4.8 reads the vertex
  // reference of a Dimension 2 medit file as z, so it cannot open MMG's or
  // coadapt's 2D files.)
  const auto dir = test::temp_dir();
  const Mesh m = two_region_mesh();

  write_gmsh_mesh(m, (dir / "m.msh").string());
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::open((dir / "m.msh").string());
  gmsh::write((dir / "theirs.mesh").string());
  gmsh::clear();
  const Mesh from_gmsh = read_medit_mesh((dir / "theirs.mesh").string());
  EXPECT_EQ(from_gmsh.n_vertices(), m.n_vertices());
  EXPECT_EQ(from_gmsh.n_triangles(), m.n_triangles());
  EXPECT_NEAR(from_gmsh.area(), m.area(), 1e-12);
  std::vector<int> regions = from_gmsh.triangle_regions;
  EXPECT_EQ(std::count(regions.begin(), regions.end(), 1),
            std::count(m.triangle_regions.begin(), m.triangle_regions.end(), 1));
}

TEST(Formats, VolumeMeshRoundTrips) {
  const auto dir = test::temp_dir();
  const VolumeMesh m = kuhn_cube(3);
  m.validate();
  EXPECT_NEAR(m.volume(), 1.0, 1e-12);
  EXPECT_EQ(m.n_triangles(), 6 * 9 * 2);
  // medit 3D: read back equal, and a second write is byte-identical.
  const std::string medit = (dir / "cube.mesh").string();
  write_volume_mesh(m, medit);
  EXPECT_EQ(medit_dimension(medit), 3);
  EXPECT_EQ(mesh_file_dimension(medit), 3);
  const VolumeMesh a = read_volume_mesh(medit);
  expect_same(m, a);
  write_volume_mesh(a, (dir / "again.mesh").string());
  EXPECT_EQ(slurp(medit), slurp(dir / "again.mesh"));
  // Gmsh 4.1.
  const std::string msh = (dir / "cube.msh").string();
  write_volume_mesh(m, msh);
  EXPECT_EQ(mesh_file_dimension(msh), 3);
  const VolumeMesh b = read_volume_mesh(msh);
  EXPECT_EQ(b.points, m.points);
  EXPECT_EQ(b.tetrahedra, m.tetrahedra);
  EXPECT_EQ(b.tetrahedron_regions, m.tetrahedron_regions);
  EXPECT_EQ(b.corners, m.corners);
  EXPECT_EQ(b.n_triangles(), m.n_triangles());
  EXPECT_EQ(b.edge_markers, m.edge_markers);
  // gmsh's medit reader opens coadapt's 3D medit file.
  const VolumeMesh c = read_gmsh_volume_mesh(medit);
  EXPECT_EQ(c.n_tetrahedra(), m.n_tetrahedra());
  EXPECT_NEAR(c.volume(), 1.0, 1e-12);
  // VTU: tetrahedra as VTK_TETRA.
  write_volume_mesh(m, (dir / "cube.vtu").string());
  const std::string vtu = slurp(dir / "cube.vtu");
  EXPECT_NE(vtu.find("NumberOfCells=\"162\""), std::string::npos);
  EXPECT_NE(vtu.find("\n10\n"), std::string::npos);
  // A 2D mesh is not a 3D mesh and back.
  EXPECT_INPUT_ERROR(read_mesh(medit), "this command needs a 2D triangle mesh");
  EXPECT_INPUT_ERROR(read_mesh(msh), "this command needs a 2D triangle mesh");
  // A wholly negatively oriented file is reoriented on reading.
  VolumeMesh neg = m;
  for (auto& t : neg.tetrahedra) std::swap(t[0], t[1]);
  {
    std::ofstream out(dir / "neg.mesh");
    out << "MeshVersionFormatted 2\nDimension 3\nVertices\n" << neg.n_vertices() << "\n";
    for (const auto& p : neg.points) out << p[0] << ' ' << p[1] << ' ' << p[2] << " 0\n";
    out << "Tetrahedra\n" << neg.n_tetrahedra() << "\n";
    for (const auto& t : neg.tetrahedra)
      out << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << ' ' << t[3] + 1 << " 1\n";
    out << "End\n";
  }
  EXPECT_NEAR(read_volume_mesh((dir / "neg.mesh").string()).volume(), 1.0, 1e-12);
}

TEST(Formats, MetricsIn3DUseMmgTensorOrder) {
  const auto dir = test::temp_dir();
  // In memory (MMG): m11 m12 m13 m22 m23 m33. In the file: m11 m12 m22 m13 m23 m33.
  VertexField f;
  f.type = 3;
  f.dimension = 3;
  f.values = {1, 0.1, 0.2, 2, 0.3, 3, /* vertex 2 */ 4, 0, 0.5, 5, 0, 6};
  const std::string path = (dir / "m.sol").string();
  write_medit_sol(f, path);
  const std::string text = slurp(path);
  EXPECT_NE(text.find("Dimension 3"), std::string::npos);
  EXPECT_NE(text.find("\n1 0.1 2 0.2 0.3 3\n"), std::string::npos) << text;
  const VertexField g = read_medit_sol(path);
  EXPECT_EQ(g.dimension, 3);
  EXPECT_EQ(g.width(), 6);
  EXPECT_EQ(g.values, f.values);
  // A hand-written MMG file: diag(1, 2, 3) with m13 = 0.5 written as "1 0 2 0.5 0 3".
  test::write_text(
      dir / "mmg.sol",
      "MeshVersionFormatted 2\nDimension 3\nSolAtVertices\n1\n1 3\n1 0 2 0.5 0 3\nEnd\n");
  const VertexField h = read_medit_sol((dir / "mmg.sol").string());
  EXPECT_EQ(h.values, (std::vector<double>{1, 0, 0.5, 2, 0, 3}));
  // Scalar 3D sizes round-trip too.
  write_medit_sol({1, {0.5, 0.25}, 3}, (dir / "s.sol").string());
  EXPECT_EQ(read_medit_sol((dir / "s.sol").string()).values, (std::vector<double>{0.5, 0.25}));
}

TEST(Formats, MmgOutputSectionsAreSkipped) {
  const auto dir = test::temp_dir();
  // What mmg3d writes around the mesh proper: ridges, required entities, normals, tangents.
  test::write_text(
      dir / "mmg.mesh",
      "MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 1\n1 0 0 1\n0 1 0 1\n0 0 1 1\n"
      "Edges\n1\n1 2 3\nRidges\n1\n1\nRequiredEdges\n1\n1\n"
      "Triangles\n1\n1 3 2 5\nRequiredTriangles\n1\n1\nTetrahedra\n1\n1 2 3 4 9\n"
      "Corners\n2\n1 2\nRequiredVertices\n1\n2\nNormals\n1\n0 0 -1\nNormalAtVertices\n1\n1 1\n"
      "Tangents\n1\n1 0 0\nTangentAtVertices\n1\n1 1\nEnd\n");
  const VolumeMesh m = read_volume_mesh((dir / "mmg.mesh").string());
  EXPECT_EQ(m.n_tetrahedra(), 1);
  EXPECT_EQ(m.tetrahedron_regions, std::vector<int>{9});
  EXPECT_EQ(m.corners, (std::vector<int>{0, 1}));
  EXPECT_NEAR(m.volume(), 1.0 / 6, 1e-15);
}

TEST(Formats, InvalidVolumeMeshesAreNamed) {
  const VolumeMesh good = kuhn_cube(2);
  ASSERT_TRUE(good.check().ok) << good.check().message;
  const auto fails = [](const VolumeMesh& m, const std::string& needle) {
    const MeshCheck c = m.check();
    EXPECT_FALSE(c.ok) << needle;
    EXPECT_NE(c.message.find(needle), std::string::npos) << c.message;
  };
  VolumeMesh m = good;
  std::swap(m.tetrahedra[5][0], m.tetrahedra[5][1]);
  fails(m, "tetrahedron 5 is inverted");
  m = good;
  m.points.push_back({2, 0, 0});
  m.vertex_refs.push_back(0);
  m.points.push_back({3, 0, 0});
  m.vertex_refs.push_back(0);
  m.points.push_back({2, 1, 0});
  m.vertex_refs.push_back(0);
  m.points.push_back({3, 1, 0});
  m.vertex_refs.push_back(0);
  const int n = good.n_vertices();
  m.tetrahedra.push_back({n, n + 1, n + 2, n + 3});
  m.tetrahedron_regions.push_back(0);
  fails(m, "is degenerate (coplanar vertices");
  m = good;
  m.tetrahedra.push_back(m.tetrahedra[3]);
  m.tetrahedron_regions.push_back(0);
  fails(m, "tetrahedra 3 and 48 are duplicates");
  m = good;
  m.triangles.push_back({0, 1, 2});  // collinear: the first three vertices lie on y = z = 0
  m.triangle_markers.push_back(1);
  fails(m, "triangle " + std::to_string(good.n_triangles()) + " is degenerate");
  m = good;
  m.triangles.push_back({0, 1, 26});  // opposite cube corners: not a face of any tetrahedron
  m.triangle_markers.push_back(1);
  fails(m, "is not a face of any tetrahedron");
  m = good;
  m.tetrahedra[0][3] = 999;
  fails(m, "references vertex 999");
  m = good;
  m.points[4][1] = std::nan("");
  fails(m, "vertex 4 has a non-finite coordinate");
  // Two cubes touching along one edge: the boundary surface is not manifold there.
  VolumeMesh two = kuhn_cube(1);
  VolumeMesh other = kuhn_cube(1);
  const int off = two.n_vertices();
  for (auto p : other.points) {
    p[0] += 1;
    p[1] += 1;
    two.points.push_back(p);
    two.vertex_refs.push_back(0);
  }
  // Merge the shared edge x = y = 1 (vertices with x=1,y=1 of the first cube
  // are x=0,y=0 of the second).
  std::vector<int> map(other.n_vertices());
  for (int v = 0; v < other.n_vertices(); ++v) {
    map[v] = off + v;
    const auto& p = other.points[v];
    if (p[0] == 0 && p[1] == 0)
      for (int u = 0; u < off; ++u)
        if (two.points[u][0] == 1 && two.points[u][1] == 1 && two.points[u][2] == p[2]) map[v] = u;
  }
  for (auto t : other.tetrahedra) {
    for (auto& v : t) v = map[v];
    two.tetrahedra.push_back(t);
    two.tetrahedron_regions.push_back(3);
  }
  // Drop the now unused duplicate points by compacting.
  std::vector<int> used(two.n_vertices(), 0), index(two.n_vertices(), -1);
  for (const auto& t : two.tetrahedra)
    for (const int v : t) used[v] = 1;
  VolumeMesh compact;
  for (int v = 0; v < two.n_vertices(); ++v)
    if (used[v])
      index[v] = compact.n_vertices(), compact.points.push_back(two.points[v]),
      compact.vertex_refs.push_back(0);
  for (auto t : two.tetrahedra) {
    for (auto& v : t) v = index[v];
    compact.tetrahedra.push_back(t);
  }
  compact.tetrahedron_regions.assign(compact.tetrahedra.size(), 0);
  fails(compact, "(non-manifold edge)");
  // Three triangles on one edge of a surface mesh.
  VolumeMesh surface;
  surface.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  surface.vertex_refs.assign(5, 0);
  surface.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  surface.triangle_markers.assign(3, 1);
  fails(surface, "has 3 triangles (non-manifold edge)");
}

TEST(Formats, BadGmshFilesAreNamed) {
  const auto dir = test::temp_dir();
  const std::string header = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
  test::write_text(dir / "truncated.msh", header + "$Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n");
  test::write_text(dir / "p2.msh",
                   header +
                       "$Nodes\n1 6 1 6\n2 1 0 6\n1\n2\n3\n4\n5\n6\n0 0 0\n1 0 0\n0 1 0\n0.5 0 "
                       "0\n0.5 0.5 0\n0 0.5 0\n"
                       "$EndNodes\n$Elements\n1 1 1 1\n2 1 9 1\n1 1 2 3 4 5 6\n$EndElements\n");
  test::write_text(dir / "lifted.msh",
                   header +
                       "$Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0.5\n$EndNodes\n"
                       "$Elements\n1 1 1 1\n2 1 2 1\n1 1 2 3\n$EndElements\n");
  test::write_text(
      dir / "quad.msh",
      header +
          "$Nodes\n1 4 1 4\n2 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n$EndNodes\n"
          "$Elements\n1 1 1 1\n2 1 3 1\n1 1 2 3 4\n$EndElements\n");
  test::write_text(dir / "flat.msh",
                   header +
                       "$Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n2 0 0\n$EndNodes\n"
                       "$Elements\n1 1 1 1\n2 1 2 1\n1 1 2 3\n$EndElements\n");
  EXPECT_INPUT_ERROR(read_gmsh_mesh((dir / "missing.msh").string()),
                     "missing.msh: cannot open file");
  EXPECT_INPUT_ERROR(read_gmsh_mesh((dir / "truncated.msh").string()),
                     "truncated.msh: gmsh cannot read the file");
  EXPECT_INPUT_ERROR(read_gmsh_mesh((dir / "p2.msh").string()),
                     "element type 'Triangle 6' (gmsh type 9) is not supported");
  EXPECT_INPUT_ERROR(read_gmsh_mesh((dir / "lifted.msh").string()), "node 3 has z = 0.5");
  EXPECT_INPUT_ERROR(read_gmsh_mesh((dir / "quad.msh").string()), "(gmsh type 3) is not supported");
  EXPECT_INPUT_ERROR(read_gmsh_mesh((dir / "flat.msh").string()),
                     "flat.msh: invalid mesh: triangle 0 is degenerate");
  EXPECT_INPUT_ERROR(read_mesh((dir / "x.stl").string()), "x.stl: unknown mesh format '.stl'");
  EXPECT_INPUT_ERROR(write_mesh(two_region_mesh(), (dir / "x.obj").string()),
                     "unknown mesh format '.obj' (.mesh, .msh or .vtu)");
  EXPECT_FALSE(fs::exists(dir / "x.obj"));
  // A mesh with marker 0 edges cannot be a Gmsh physical group; nothing is written.
  Mesh zero = two_region_mesh();
  zero.edge_markers[0] = 0;
  EXPECT_INPUT_ERROR(write_gmsh_mesh(zero, (dir / "zero.msh").string()),
                     "edge marker 0 cannot be written to Gmsh");
  EXPECT_FALSE(fs::exists(dir / "zero.msh"));
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << "temporary left: " << e.path();
}

TEST(Formats, CorruptCountsFailBeforeAllocating) {
  const auto dir = test::temp_dir();
  test::write_text(dir / "huge.mesh",
                   "MeshVersionFormatted 2\nDimension 2\nVertices\n199999999\n0 0 1\n");
  EXPECT_INPUT_ERROR(
      read_medit_mesh((dir / "huge.mesh").string()),
      "huge.mesh:3: 'vertices' announces 199999999 entries but the file ends before them");
  test::write_text(dir / "huge.sol",
                   "MeshVersionFormatted 2\nDimension 2\nSolAtVertices\n199999999\n1 3\n1 0 1\n");
  EXPECT_INPUT_ERROR(read_medit_sol((dir / "huge.sol").string()), "announces 199999999 vertices");
  test::write_text(dir / "tet2d.mesh",
                   "MeshVersionFormatted 2\nDimension 2\nVertices\n1\n0 0 1\nTetrahedra\n0\n");
  EXPECT_INPUT_ERROR(read_medit_mesh((dir / "tet2d.mesh").string()),
                     "tet2d.mesh:6: 'Tetrahedra' in a Dimension 2 file");
}

TEST(Formats, ReadsFreeFemMeshes) {
  // What FreeFem++ 4.11's savemesh writes (square(2, 1)): BAMG's identifier,
  // geometry link and sub-domain sections around the medit sections.
  const auto dir = test::temp_dir();
  test::write_text(
      dir / "ff.mesh",
      "MeshVersionFormatted 1\n\nDimension\n2\n\nIdentifier\n\";1, Date: 26/12/13 12:27 55s\"\n\n"
      "Geometry\n\"small.mesh.gmsh\"\n\nVertices\n6\n0 0 4\n0.5 0 1\n1 0 2\n0 1 4\n0.5 1 3\n1 1 "
      "3\n\n"
      "Edges\n6\n1 2 1\n2 3 1\n3 6 2\n5 4 3\n6 5 3\n4 1 4\n\nTriangles\n4\n1 2 5 0\n1 5 4 0\n2 3 6 "
      "0\n2 6 5 0\n\n"
      "SubDomainFromMesh\n1\n3 1 1 0\n\nSubDomainFromGeom\n1\n2 1 1 "
      "0\n\nVertexOnGeometricVertex\n6\n 1 1\n 2 2\n"
      " 3 3\n 4 4\n 5 5\n 6 6\n\nVertexOnGeometricEdge\n0\n\nEdgeOnGeometricEdge\n6\n1 1\n2 2\n3 "
      "3\n4 4\n5 5\n6 6\n\nEnd\n");
  const Mesh m = read_mesh((dir / "ff.mesh").string());
  EXPECT_EQ(m.n_vertices(), 6);
  EXPECT_EQ(m.n_triangles(), 4);
  EXPECT_EQ(m.edge_markers, (std::vector<int>{1, 1, 2, 3, 3, 4}));
  EXPECT_NEAR(m.area(), 1.0, 1e-15);
  test::write_text(dir / "bad.mesh", "MeshVersionFormatted 1\nDimension 2\nIdentifier\nnoquote\n");
  EXPECT_INPUT_ERROR(read_mesh((dir / "bad.mesh").string()),
                     "bad.mesh:3: 'identifier' expects a quoted string, found 'noquote'");
}

TEST(Formats, AnIndependentReaderOpensWhatCoadaptWrites) {
  // meshio (Debian python3-meshio): its own medit, Gmsh and VTU readers, on
  // every mesh format coadapt writes, 2D and 3D.
  const auto dir = test::temp_dir();
  const Mesh m2 = two_region_mesh();
  const VolumeMesh m3 = kuhn_cube(3);
  const std::string script = COADAPT_TESTS_DIR "/formats/meshio_read.py";
  for (const char* ext : {".mesh", ".msh", ".vtu"}) {
    const std::string f2 = (dir / (std::string("flat") + ext)).string();
    const std::string f3 = (dir / (std::string("cube") + ext)).string();
    write_mesh(m2, f2);
    write_volume_mesh(m3, f3);
    EXPECT_EQ(std::system(("/usr/bin/python3 " + script + " " + f2 + " " +
                           std::to_string(m2.n_vertices()) + " triangle " +
                           std::to_string(m2.n_triangles()) + " 6")
                              .c_str()),
              0)
        << f2;
    EXPECT_EQ(std::system(("/usr/bin/python3 " + script + " " + f3 + " " +
                           std::to_string(m3.n_vertices()) + " tetra " +
                           std::to_string(m3.n_tetrahedra()) + " 1")
                              .c_str()),
              0)
        << f3;
  }
}

TEST(Formats, AFileThatCorruptsGmshIsAnInputError) {
  // Found by fuzz_gmsh: gmsh 4.8 corrupts its heap reading this $Entities
  // section. The read happens in a child process, so this process stays
  // intact and the answer is an InputError naming the file (which one
  // depends on whether the child survives: under ASan it aborts).
  const std::string path = COADAPT_TESTS_DIR "/data/gmsh-heap-corruption.msh";
  for (int i = 0; i < 3; ++i)
    EXPECT_INPUT_ERROR(read_gmsh_mesh(path), "gmsh-heap-corruption.msh: ");
  // And gmsh still works afterwards.
  const auto dir = test::temp_dir();
  write_gmsh_mesh(two_region_mesh(), (dir / "ok.msh").string());
  EXPECT_EQ(read_gmsh_mesh((dir / "ok.msh").string()).n_triangles(), 48);
}
