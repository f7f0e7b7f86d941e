// The initial mesh of a problem file: its domain meshed by CGAL's
// constrained Delaunay refinement, or the mesh file it names.
#include <filesystem>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/volume_domain.hpp"
#include "coadapt/solver/parameters.hpp"

namespace coadapt {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

namespace {
std::string file_name(const ProblemFile& file) { return file.path.empty() ? "problem" : file.path; }
}  // namespace

Mesh initial_mesh(const ProblemFile& file) {
  namespace fs = std::filesystem;
  const std::string& spec = file.problem.domain;
  COADAPT_CHECK(file.problem.dimension == 2, file_name(file), ": Problem/domain '", spec,
                "' is 3D; this needs a 2D domain");
  if (ends_with(spec, ".mesh") || ends_with(spec, ".msh")) {
    fs::path p(spec);
    if (p.is_relative()) p = fs::path(file.base_dir) / p;
    return read_mesh(p.string(), file.mesh.ridge_angle);
  }
  TriangulateOptions options;
  options.max_edge = file.mesh.initial_size;
  options.ridge_angle = file.mesh.ridge_angle;
  const Domain domain = parse_domain(spec, file.base_dir);
  try {
    return triangulate(domain, options);
  } catch (const InputError& e) {
    // Name the file and the domain (triangulate knows neither).
    throw InputError(detail::concat(file_name(file), ": Problem/domain '", spec, "': ", e.what()));
  }
}

VolumeMesh initial_volume_mesh(const ProblemFile& file) {
  COADAPT_CHECK(file.problem.dimension == 3, file_name(file), ": Problem/domain '",
                file.problem.domain, "' is 2D; this needs a 3D domain");
  try {
    return initial_volume_mesh(file.problem.domain, file.base_dir, file.mesh.initial_size);
  } catch (const InputError& e) {
    throw InputError(detail::concat(file_name(file), ": Problem/domain: ", e.what()));
  }
}

}  // namespace coadapt
