// medit .mesh (2D and 3D) and .sol readers. A file that reads must write
// and read back to the same mesh.
#include "coadapt/mesh/io.hpp"
#include "fuzz_util.hpp"

using namespace coadapt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::input_file(data, size, ".mesh");
  fuzz::expect_clean([&] {
    const Mesh m = read_medit_mesh(path);
    write_medit_mesh(m, path);
    const Mesh back = read_medit_mesh(path);
    fuzz::require(back.points == m.points && back.triangles == m.triangles, "2D medit round trip");
  });
  fuzz::input_file(data, size, ".mesh");
  fuzz::expect_clean([&] {
    const VolumeMesh m = read_medit_volume_mesh(path);
    write_medit_volume_mesh(m, path);
    const VolumeMesh back = read_medit_volume_mesh(path);
    fuzz::require(back.points == m.points && back.tetrahedra == m.tetrahedra,
                  "3D medit round trip");
  });
  fuzz::input_file(data, size, ".mesh");
  fuzz::expect_clean([&] {
    const VertexField f = read_medit_sol(path);
    write_medit_sol(f, path);
    fuzz::require(read_medit_sol(path).values == f.values, "medit .sol round trip");
  });
  std::remove(path.c_str());
  return 0;
}
