// Mesh drawings: vector for small meshes, a bounded raster for large ones.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/mesh_svg.hpp"
#include "coadapt/mesh/volume_domain.hpp"

namespace coadapt {
namespace {

Mesh square(double h) { return triangulate(Domain::rectangle(0, 1, 0, 1), {h}); }

TEST(MeshSvg, SmallMeshIsDrawnAsPolygons) {
  const Mesh m = square(0.2);
  const std::string svg = mesh_svg(m, std::vector<double>(m.n_triangles(), 0.5));
  std::size_t polygons = 0;
  for (auto p = svg.find("<polygon"); p != std::string::npos; p = svg.find("<polygon", p + 1))
    ++polygons;
  EXPECT_EQ(polygons, static_cast<std::size_t>(m.n_triangles()));
  EXPECT_EQ(svg.find("<image"), std::string::npos);
}

TEST(MeshSvg, MillionTrianglesStayUnderFiveMegabytes) {
  Mesh m = square(0.02);
  while (m.n_triangles() < 1000000) m = refine_uniform(m);
  const std::string svg = mesh_svg(m, std::vector<double>(m.n_triangles(), 0.9));
  EXPECT_LT(svg.size(), 5u << 20) << svg.size() << " bytes";
  EXPECT_NE(svg.find("data:image/png;base64,iVBORw0KGgo"), std::string::npos) << "an embedded PNG";
  EXPECT_EQ(svg.find("<polygon"), std::string::npos);
  // The boundary is drawn as vectors on top of the raster.
  std::size_t lines = 0;
  for (auto p = svg.find("<line"); p != std::string::npos; p = svg.find("<line", p + 1)) ++lines;
  EXPECT_EQ(lines, static_cast<std::size_t>(m.n_edges()));
}

TEST(MeshSvg, RasterJustAboveTheVectorLimit) {
  Mesh m = square(0.01);
  const std::string svg = mesh_svg(m, {}, m.n_triangles() - 1);
  EXPECT_NE(svg.find("<image"), std::string::npos);
  EXPECT_LT(svg.size(), 5u << 20);
}

// The cut of a tetrahedral mesh by a plane: a conforming planar mesh whose
// area is the section's and whose marked edges are its outline.
TEST(MeshSvg, VolumeCutIsTheSection) {
  const VolumeMesh box = structured_box(4, 3, 5, {0, 2, 0, 1, 0, 1});
  std::vector<double> values;
  const Mesh cut =
      volume_cut(box, 2, 0.5 + 1e-6, std::vector<double>(box.n_tetrahedra(), 0.5), &values);
  EXPECT_NEAR(cut.area(), 2.0, 1e-9);
  EXPECT_EQ(values.size(), cut.triangles.size());
  double outline = 0;
  for (const auto& e : cut.edges)
    outline += std::hypot(cut.points[e[1]][0] - cut.points[e[0]][0],
                          cut.points[e[1]][1] - cut.points[e[0]][1]);
  EXPECT_NEAR(outline, 6.0, 1e-9);
  // Every cut point is shared: the triangles meet edge to edge.
  std::map<std::pair<int, int>, int> count;
  for (const auto& t : cut.triangles)
    for (int i = 0; i < 3; ++i) ++count[std::minmax(t[i], t[(i + 1) % 3])];
  int boundary = 0;
  for (const auto& [e, n] : count) {
    EXPECT_LE(n, 2);
    boundary += n == 1;
  }
  EXPECT_EQ(boundary, static_cast<int>(cut.edges.size()));
  const std::string svg = volume_cut_svg(box, std::vector<double>(box.n_tetrahedra(), 1.0));
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("<polygon"), std::string::npos);
}

}  // namespace
}  // namespace coadapt
