// `coadapt tetmesh` and the 3D half of `coadapt quality`.
#include "tet_commands.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/expression.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/tetmesh.hpp"

namespace coadapt {

namespace {

std::vector<double> numbers(const std::string& text, std::size_t n, const char* what) {
  std::vector<double> out;
  for (const auto& part : detail::split(text, ',')) {
    char* end = nullptr;
    const double v = std::strtod(part.c_str(), &end);
    COADAPT_CHECK(!part.empty() && end && *end == '\0' && std::isfinite(v), what, ": '", text,
                  "' is not ", n, " numbers separated by commas");
    out.push_back(v);
  }
  COADAPT_CHECK(out.size() == n, what, ": '", text, "' is not ", n, " numbers separated by commas");
  return out;
}

nlohmann::json quality_json(const TetQuality& q) {
  return {
      {"n_tetrahedra", q.n_tetrahedra},           {"dihedral_min_deg", q.dihedral_min},
      {"dihedral_max_deg", q.dihedral_max},       {"radius_ratio_min", q.radius_ratio_min},
      {"radius_ratio_mean", q.radius_ratio_mean}, {"mean_ratio_min", q.mean_ratio_min},
      {"mean_ratio_mean", q.mean_ratio_mean},     {"tetrahedra_below_10_deg", q.below_10_degrees}};
}

void write_json_file(const nlohmann::json& j, const std::string& path) {
  if (path.empty()) return;
  const std::string text = j.dump(2) + "\n";
  write_file_atomically(path, [&](std::ostream& o) { o << text; });
}

}  // namespace

int run_tetmesh(const TetMeshArgs& a) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto ext = std::filesystem::path(a.out).extension().string();
  COADAPT_CHECK(ext == ".mesh" || ext == ".msh" || ext == ".vtu", a.out,
                ": unknown output format '", ext, "' (.mesh, .msh or .vtu)");
  TetMeshOptions o;
  o.recovery = a.recovery == "constrained" ? Recovery::Constrained : Recovery::Conforming;
  o.cvdt_iterations = a.optimize == "none" ? 0 : a.cvdt_iterations;
  o.cvdt_mean_ratio = a.cvdt_mean_ratio;
  std::shared_ptr<ExpressionList> size;
  if (!a.size_expr.empty()) {
    size = std::make_shared<ExpressionList>(a.size_expr, 1, "--size-expr", "", 3);
    o.size = [size](const Point3& p) {
      const double h = size->at(p)[0];
      COADAPT_CHECK(h > 0, "--size-expr: the size ", h, " at (", p[0], ", ", p[1], ", ", p[2],
                    ") must be positive");
      return h;
    };
  }
  for (const auto& h : a.holes) {
    const auto v = numbers(h, 3, "--hole");
    o.holes.push_back({v[0], v[1], v[2]});
  }
  for (const auto& r : a.regions) {
    const auto v = numbers(r, 4, "--region");
    COADAPT_CHECK(v[3] == std::floor(v[3]) && v[3] > 0 && v[3] < 2147483647.0, "--region: '", r,
                  "': the reference must be a positive integer");
    o.region_seeds.push_back({{v[0], v[1], v[2]}, static_cast<int>(v[3])});
  }
  const auto t_read = Clock::now();
  const Surface s = read_surface(a.surface);
  const double read_s = std::chrono::duration<double>(Clock::now() - t_read).count();
  if (!a.quiet)
    o.progress = [&](const std::string& phase) {
      std::fprintf(stderr, "\r  tetmesh: %-10s done at %6.2f s", phase.c_str(),
                   std::chrono::duration<double>(Clock::now() - start).count());
    };
  TetMeshReport r;
  const VolumeMesh m = tetmesh(s, o, &r);
  if (!a.quiet) std::fprintf(stderr, "\n");
  const auto t_write = Clock::now();
  write_volume_mesh(m, a.out);
  std::vector<std::string> outputs{a.out};
  if (a.vtu && ext != ".vtu") {
    const std::string vtu = (std::filesystem::path(a.out).replace_extension(".vtu")).string();
    write_vtu(m, vtu);
    outputs.push_back(vtu);
  }
  const double write_s = std::chrono::duration<double>(Clock::now() - t_write).count();

  nlohmann::json j;
  j["input"] = {{"surface", a.surface},
                {"vertices", r.input_vertices},
                {"triangles", r.input_triangles},
                {"facets", r.facets}};
  j["recovery"] = a.recovery;
  j["steiner_points"] = {{"surface", r.steiner_surface}, {"interior", r.steiner_interior}};
  if (r.steiner_conforming > 0) j["steiner_points"]["moved_off_surface"] = r.steiner_conforming;
  j["vertices"] = r.vertices;
  j["tetrahedra"] = r.tetrahedra;
  j["boundary_triangles"] = r.boundary_triangles;
  j["regions"] = r.regions;
  j["quality"] = quality_json(r.quality);
  j["edges_within_size"] = r.size_share;
  j["cvdt"] = {{"iterations", r.cvdt_iterations},
               {"energy", r.cvdt_energy},
               {"mean_ratio_mean", r.cvdt_mean_ratio}};
  j["slivers"] = {{"flips", r.flips}, {"moves", r.moves}};
  nlohmann::json times = {{"read", read_s}};
  for (const auto& [name, sec] : r.times) times[name] = sec;
  times["write"] = write_s;
  times["total"] = std::chrono::duration<double>(Clock::now() - start).count();
  j["times"] = times;
  j["outputs"] = outputs;
  write_json_file(j, a.json);
  if (!a.quiet)
    std::printf(
        "wrote %s: %d vertices, %d tetrahedra (%d regions), %d boundary triangles; Steiner "
        "points after recovery %d on the surface, %d inside; dihedral %.1f..%.1f deg, mean ratio "
        "min %.3f mean %.3f; %.0f tetrahedra/s\n",
        a.out.c_str(), r.vertices, r.tetrahedra, r.regions, r.boundary_triangles, r.steiner_surface,
        r.steiner_interior, r.quality.dihedral_min, r.quality.dihedral_max,
        r.quality.mean_ratio_min, r.quality.mean_ratio_mean,
        r.tetrahedra / times["total"].get<double>());
  return 0;
}

int run_quality_3d(const std::string& mesh, const std::string& json) {
  const auto start = std::chrono::steady_clock::now();
  const VolumeMesh m = read_volume_mesh(mesh);
  COADAPT_CHECK(m.n_tetrahedra() > 0, mesh, ": no tetrahedra to measure");
  nlohmann::json j = quality_json(tet_quality(m));
  j["n_vertices"] = m.n_vertices();
  j["time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << j.dump(2) << '\n';
  write_json_file(j, json);
  return 0;
}

}  // namespace coadapt
