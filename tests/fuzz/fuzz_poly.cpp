// Triangle .poly reader and PSLG validation; small valid domains are also
// triangulated (CGAL CDT + refinement) and the mesh validated.
#include <algorithm>
#include <cmath>

#include "coadapt/mesh/domain.hpp"
#include "fuzz_util.hpp"

using namespace coadapt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::input_file(data, size, ".poly");
  fuzz::expect_clean([&] {
    const Domain d = read_poly(path);  // validated
    if (d.vertices.size() > 64) return;
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (const auto& p : d.vertices)
      for (int c = 0; c < 2; ++c) lo[c] = std::min(lo[c], p[c]), hi[c] = std::max(hi[c], p[c]);
    const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
    if (!(extent > 1e-6 && extent < 1e6)) return;
    // Well-scaled inputs only: a coarse size bound keeps each run short, and
    // features no smaller than 1/1000 of the extent keep the refinement's
    // grading from filling it with 10⁶ triangles (legitimate work, not a
    // hang: a vertex 666,600 away from a unit hole took 6 s in release).
    double feature = 1e300;
    for (std::size_t i = 0; i < d.vertices.size(); ++i)
      for (std::size_t j = i + 1; j < d.vertices.size(); ++j)
        feature = std::min(feature, std::hypot(d.vertices[i][0] - d.vertices[j][0],
                                               d.vertices[i][1] - d.vertices[j][1]));
    if (!(feature >= 1e-3 * extent)) return;
    TriangulateOptions o;
    o.max_edge = extent / 4;
    const Mesh m = triangulate(d, o);
    fuzz::require(m.check().ok, "triangulation is valid");
  });
  std::remove(path.c_str());
  return 0;
}
