// The .msh functions of io.hpp, through the Gmsh plugin (gmsh_plugin.hpp).
#include <dlfcn.h>

#include <filesystem>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "gmsh_plugin.hpp"
#include "mesh_file_helpers.hpp"

namespace coadapt {

const detail::GmshIo& detail::gmsh_io() {
#ifdef COADAPT_GMSH_PLUGIN
  // The plugin lies beside this library (build tree and installation alike).
  static const GmshIo* io = [] {
    Dl_info info{};
    COADAPT_VERIFY(dladdr(reinterpret_cast<void*>(&detail::gmsh_io), &info) && info.dli_fname,
                   "cannot locate libcoadapt_mesh");
    const std::string path =
        (std::filesystem::path(info.dli_fname).parent_path() / COADAPT_GMSH_PLUGIN).string();
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    COADAPT_VERIFY(handle, "cannot load the Gmsh plugin ", path, ": ", dlerror());
    using Entry = const GmshIo* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(handle, "coadapt_gmsh_io"));
    COADAPT_VERIFY(entry, "the Gmsh plugin ", path, " has no coadapt_gmsh_io");
    return entry();
  }();
  return *io;
#else
  return *coadapt_gmsh_io();
#endif
}

int detail::gmsh_dimension(const std::string& path) { return gmsh_io().dimension(path); }
Mesh read_gmsh_mesh(const std::string& path, double ridge_angle) {
  return detail::gmsh_io().read_mesh(path, ridge_angle);
}
VolumeMesh read_gmsh_volume_mesh(const std::string& path) {
  return detail::gmsh_io().read_volume_mesh(path);
}
void write_gmsh_mesh(const Mesh& mesh, const std::string& path) {
  detail::gmsh_io().write_mesh(mesh, path);
}
void write_gmsh_volume_mesh(const VolumeMesh& mesh, const std::string& path) {
  detail::gmsh_io().write_volume_mesh(mesh, path);
}

}  // namespace coadapt
