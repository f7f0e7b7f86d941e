// The remesher on small random metrics: the input bytes define a structured
// background mesh (2..6 squares a side) and one tensor per vertex (sizes in
// [0.01, 1], anisotropy up to 100, any angle). The result must be a valid
// mesh with no inverted element, whatever the metric.
#include <cmath>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/metric.hpp"
#include "coadapt/mesh/quality.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "fuzz_util.hpp"

using namespace coadapt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const int n = 2 + data[0] % 5;
  const Mesh background = structured_rectangle(n, n);
  std::size_t k = 1;
  const auto byte = [&] { return k < size ? data[k++] : std::uint8_t(0); };
  Metric m;
  for (int v = 0; v < background.n_vertices(); ++v) {
    const double h1 = std::pow(10.0, -2.0 * byte() / 255);                     // [0.01, 1]
    const double h2 = std::min(1.0, h1 * std::pow(10.0, 2.0 * byte() / 255));  // anisotropy <= 100
    const double theta = 3.141592653589793 * byte() / 256;
    m.tensors.push_back(from_sizes(h1, h2, theta));
  }
  fuzz::expect_clean([&] {
    const BackgroundMetric field(background, m);
    RemeshOptions o;
    o.acvt.iterations = 2 + byte() % 4;
    o.max_vertices = 50000;
    const Mesh out = remesh(background, field, o);
    fuzz::require(out.check().ok, "remeshed mesh is valid");
    fuzz::require(measure(out, sample(field, out)).inverted == 0, "no inverted element");
  });
  return 0;
}
