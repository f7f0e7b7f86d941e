// Gmsh .msh reading through libgmsh (2D and 3D) and coadapt's checks after it.
#include "coadapt/mesh/io.hpp"
#include "fuzz_util.hpp"

using namespace coadapt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::input_file(data, size, ".msh");
  fuzz::expect_clean([&] {
    const Mesh m = read_gmsh_mesh(path);
    fuzz::require(m.check().ok, "2D Gmsh mesh is valid");
  });
  fuzz::input_file(data, size, ".msh");
  fuzz::expect_clean([&] {
    const VolumeMesh m = read_gmsh_volume_mesh(path);
    fuzz::require(m.check().ok, "3D Gmsh mesh is valid");
  });
  std::remove(path.c_str());
  return 0;
}
