#pragma once
// The seam between coadapt_mesh and its Gmsh plugin (gmsh_io.cpp): a table
// of the plugin's functions, handed out by its one exported symbol.
#include <string>

#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/volume_mesh.hpp"

#define COADAPT_GMSH_EXPORT __attribute__((visibility("default")))

namespace coadapt::detail {

struct GmshIo {
  int (*dimension)(const std::string& path);
  Mesh (*read_mesh)(const std::string& path, double ridge_angle);
  VolumeMesh (*read_volume_mesh)(const std::string& path);
  void (*write_mesh)(const Mesh& mesh, const std::string& path);
  void (*write_volume_mesh)(const VolumeMesh& mesh, const std::string& path);
};

/// The plugin's table, loaded on the first call. \throws InternalError when
/// the plugin cannot be loaded (a broken installation).
const GmshIo& gmsh_io();

}  // namespace coadapt::detail

extern "C" COADAPT_GMSH_EXPORT const coadapt::detail::GmshIo* coadapt_gmsh_io();
