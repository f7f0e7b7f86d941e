// medit .mesh/.sol: exact round trips, MMG conventions, located errors.
#include <gtest/gtest.h>

#include <filesystem>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/io.hpp"
#include "test_util.hpp"

using namespace coadapt;

TEST(Medit, MeshRoundTripIsExact) {
  const auto dir = test::temp_dir();
  Domain d = Domain::rectangle_with_hole(0, 1, 0, 1, 0.3, 0.6, 0.3, 0.6);
  d.regions.push_back({{0.1, 0.1}, 3, -1});
  const Mesh m = refine_uniform(triangulate(d, {0.15}));
  const auto path = (dir / "m.mesh").string();
  write_medit_mesh(m, path);
  const Mesh r = read_medit_mesh(path);
  EXPECT_EQ(r.points, m.points);  // 17 significant digits: bitwise equal
  EXPECT_EQ(r.triangles, m.triangles);
  EXPECT_EQ(r.edges, m.edges);
  EXPECT_EQ(r.edge_markers, m.edge_markers);
  EXPECT_EQ(r.triangle_regions, m.triangle_regions);
  EXPECT_EQ(r.vertex_kinds, m.vertex_kinds);
  EXPECT_EQ(r.vertex_markers, m.vertex_markers);
  // No temporary file is left behind.
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
}

TEST(Medit, SolRoundTrip) {
  const auto dir = test::temp_dir();
  const VertexField scalar{1, {1.0, -2.5, 1e-300, 3.141592653589793}};
  write_medit_sol(scalar, (dir / "s.sol").string());
  const auto s = read_medit_sol((dir / "s.sol").string());
  EXPECT_EQ(s.type, 1);
  EXPECT_EQ(s.values, scalar.values);
  const VertexField tensor{3, {1, 0.5, 2, 4, 0, 4}};
  write_medit_sol(tensor, (dir / "t.sol").string());
  const auto t = read_medit_sol((dir / "t.sol").string());
  EXPECT_EQ(t.type, 3);
  EXPECT_EQ(t.n_vertices(), 2);
  EXPECT_EQ(t.values, tensor.values);
}

TEST(Medit, ReadsMmgStyleFileWithoutEdgesAndClockwise) {
  const auto dir = test::temp_dir();
  // Keywords in any case, comments, no Edges section, clockwise triangles.
  const auto path = test::write_text(dir / "cw.mesh", R"(MeshVersionFormatted 2
# written by another tool
Dimension
2
vertices
4
0 0 0
1 0 0
1 1 0
0 1 0
Triangles
2
1 3 2 0
1 4 3 0
End
)");
  const Mesh m = read_medit_mesh(path);
  EXPECT_TRUE(m.check().ok);
  EXPECT_EQ(m.n_edges(), 4);
  EXPECT_DOUBLE_EQ(m.area(), 1.0);
}

TEST(Medit, LocatedErrors) {
  const auto dir = test::temp_dir();
  const auto head =
      std::string("MeshVersionFormatted 2\nDimension 2\nVertices\n3\n0 0 0\n1 0 0\n0 1 0\n");
  EXPECT_INPUT_ERROR(
      read_medit_mesh(test::write_text(dir / "a.mesh", head + "Triangles\n1\n1 2 4 0\nEnd\n")),
      "a.mesh:10: triangle vertex = 4 outside [1, 3]");
  EXPECT_INPUT_ERROR(
      read_medit_mesh(test::write_text(dir / "b.mesh", head + "Triangles\n1\n1 2 0 0\n")),
      "b.mesh:10: triangle vertex = 0 outside [1, 3]");
  EXPECT_INPUT_ERROR(
      read_medit_mesh(test::write_text(dir / "c.mesh", head + "Triangles\n1\n1 2\n")),
      "c.mesh:8: 'triangles' announces 1 entries but the file ends before them");
  EXPECT_INPUT_ERROR(read_medit_mesh(test::write_text(dir / "d.mesh", head + "Foo\n1\n")),
                     "d.mesh:8: unknown medit keyword 'foo'");
  EXPECT_INPUT_ERROR(
      read_medit_mesh(test::write_text(
          dir / "e.mesh", "MeshVersionFormatted 2\nDimension 2\nVertices\n1\n0 nan 0\n")),
      "e.mesh:5: vertex y is not finite");
  EXPECT_INPUT_ERROR(
      read_medit_mesh(test::write_text(dir / "f.mesh", "Dimension 3\nVertices\n0\n")),
      "f.mesh: no vertices");
  EXPECT_INPUT_ERROR(
      read_medit_mesh(test::write_text(
          dir / "z.mesh",
          "Dimension 3\nVertices\n3\n0 0 0 0\n1 0 0.5 0\n0 1 0 0\nTriangles\n1\n1 2 3 0\n")),
      "z.mesh: vertex 2 has z = 0.5; a 2D mesh must lie in the plane z = 0");
  // Degenerate triangle (collinear vertices).
  EXPECT_INPUT_ERROR(
      read_medit_mesh(test::write_text(dir / "g.mesh",
                                       "MeshVersionFormatted 2\nDimension 2\nVertices\n4\n0 0 0\n1 "
                                       "0 0\n2 0 0\n0 1 0\nTriangles\n2\n1 2 4 0\n1 2 3 0\nEnd\n")),
      "g.mesh: invalid mesh: triangle 1 is degenerate");
  // Inverted element in an otherwise counter-clockwise mesh.
  EXPECT_INPUT_ERROR(
      read_medit_mesh(test::write_text(dir / "h.mesh",
                                       "MeshVersionFormatted 2\nDimension 2\nVertices\n4\n0 0 0\n1 "
                                       "0 0\n1 1 0\n0 1 0\nTriangles\n2\n1 2 3 0\n1 4 3 0\nEnd\n")),
      "inverted");
  EXPECT_INPUT_ERROR(read_medit_mesh((dir / "missing.mesh").string()), "cannot open");
  EXPECT_INPUT_ERROR(
      read_medit_sol(test::write_text(
          dir / "a.sol", "MeshVersionFormatted 2\nDimension 2\nSolAtVertices\n3\n1 1\n1.0\n2.0\n")),
      "a.sol:3: 'SolAtVertices' announces 3 vertices of 1 values but the file ends before them");
  EXPECT_INPUT_ERROR(
      read_medit_sol(test::write_text(
          dir / "b.sol", "MeshVersionFormatted 2\nDimension 2\nSolAtVertices\n1\n1 2\n1.0 2.0\n")),
      "b.sol:5: solution type 2 is not supported");
}

TEST(Medit, FailedWriteLeavesNothing) {
  const auto dir = test::temp_dir();
  const auto target = dir / "x.mesh";
  EXPECT_THROW(write_file_atomically(target.string(),
                                     [](std::ostream& o) {
                                       o << "partial";
                                       throw InputError("simulated failure");
                                     }),
               InputError);
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 0);
}
