// Closed-surface readers (OFF; STL when the input starts with "solid") and
// the surface checks; small well-scaled surfaces that pass are meshed by
// `tetmesh`, conforming and constrained, and each result validated against
// the surface.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "coadapt/mesh/tetmesh.hpp"
#include "fuzz_util.hpp"

using namespace coadapt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const bool stl = size >= 5 && std::memcmp(data, "solid", 5) == 0;
  const std::string path = fuzz::input_file(data, size, stl ? ".stl" : ".off");
  fuzz::expect_clean([&] {
    const Surface s = read_surface(path);
    if (s.points.size() > 40 || s.triangles.size() > 80) return;
    check_surface(s, "fuzz");
    Point3 lo = s.points[0], hi = lo;
    for (const auto& p : s.points)
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    if (!(extent > 1e-6 && extent < 1e6)) return;
    // Features no smaller than 1/100 of the extent keep the refinement
    // short (legitimate work on a tiny feature is not a hang).
    double feature = 1e300;
    for (std::size_t i = 0; i < s.points.size(); ++i)
      for (std::size_t j = i + 1; j < s.points.size(); ++j) {
        const double d =
            std::hypot(s.points[i][0] - s.points[j][0], s.points[i][1] - s.points[j][1],
                       s.points[i][2] - s.points[j][2]);
        feature = std::min(feature, d);
      }
    if (!(feature >= 1e-2 * extent)) return;
    TetMeshOptions o;
    const double h = extent / 3;
    o.size = [h](const Point3&) { return h; };
    o.cvdt_iterations = 2;
    o.max_vertices = 3000;  // beyond: a NumericalError, the clean answer to a costly input
    const VolumeMesh m = tetmesh(s, o);
    fuzz::require(check_tetmesh(m, s, Recovery::Conforming).ok, "the mesh covers the surface");
    o.recovery = Recovery::Constrained;
    const VolumeMesh c = tetmesh(s, o);
    fuzz::require(check_tetmesh(c, s, Recovery::Constrained).ok,
                  "the constrained mesh keeps every input triangle");
  });
  std::remove(path.c_str());
  return 0;
}
