// Mesh drawings: vector for small meshes, a bounded raster for large ones.
#include <gtest/gtest.h>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/mesh_svg.hpp"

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

}  // namespace
}  // namespace coadapt
