// bench_tetmesh: the tetrahedral mesher beside TetGen (when `tetgen` is on
// the PATH) and CGAL, side by side in one run.
//
// - kernel: Delaunay tetrahedralization of N random points in a cube —
//   coadapt's kernel, CGAL's Delaunay_triangulation_3 (spatially sorted
//   range insertion) and TetGen (its own "Delaunay seconds", and the
//   whole process);
// - quality meshing: `coadapt tetmesh` and `tetgen -pq1.2/15 -a V` (V the
//   volume of the regular tetrahedron of edge h) as processes on the same
//   surface file: time, tetrahedra, tetrahedra per second, Steiner points,
//   dihedral angles and mean ratio (measured by the same code on both
//   outputs);
// - growth of the quality meshing with the size.
//
//   bench_tetmesh [--points N,N,...] [--sizes h,h,...] [--coadapt PATH] [--quick] [--no-peers]
//                 [--growth h,h,...]   (the sphere at each size, coadapt alone: time, RSS)
//                 [--constrained-only] (only the constrained-recovery table)
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/tetmesh.hpp"
#include "mesh/tet_surfaces.hpp"
#include "tet_delaunay.hpp"

using namespace coadapt;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::vector<double> parse_list(const std::string& s) {
  std::vector<double> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::atof(item.c_str()));
  return out;
}

bool g_peers = true;

bool have(const char* program) {
  if (!g_peers) return false;
  return std::system((std::string("command -v ") + program + " >/dev/null 2>&1").c_str()) == 0;
}

/// Runs a shell command, returns its wall time (negative on failure) and
/// its standard output.
double run(const std::string& cmd, std::string* out = nullptr) {
  const auto t = Clock::now();
  const std::string capture = fs::temp_directory_path() / "bench_tetmesh.out";
  const int rc = std::system((cmd + " > " + capture + " 2>&1").c_str());
  const double s = seconds_since(t);
  if (out) {
    std::ifstream in(capture);
    std::stringstream ss;
    ss << in.rdbuf();
    *out = ss.str();
  }
  return rc == 0 ? s : -1;
}

double tetgen_number(const std::string& text, const std::string& label) {
  const auto p = text.find(label);
  if (p == std::string::npos) return -1;
  return std::atof(text.c_str() + p + label.size());
}

void kernel(const std::vector<double>& sizes, const fs::path& dir) {
  std::printf("\n## Delaunay kernel: N random points in the unit cube\n\n");
  std::printf(
      "| points | tets | coadapt s | CGAL s | TetGen Delaunay s | TetGen process s |"
      " coadapt tets/s | CGAL/coadapt | TetGen/coadapt |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const double dn : sizes) {
    const int n = static_cast<int>(dn);
    std::mt19937_64 g(12345);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<Point3> pts(n);
    for (auto& p : pts) p = {u(g), u(g), u(g)};
    auto t = Clock::now();
    detail::Delaunay3 dt({0, 0, 0}, {1, 1, 1});
    dt.insert_all(pts);
    const double ours = seconds_since(t);
    const int ntets = dt.n_tets_alive();
    using K = CGAL::Exact_predicates_inexact_constructions_kernel;
    std::vector<K::Point_3> kp(n);
    for (int i = 0; i < n; ++i) kp[i] = K::Point_3(pts[i][0], pts[i][1], pts[i][2]);
    t = Clock::now();
    CGAL::Delaunay_triangulation_3<K> cgal(kp.begin(), kp.end());
    const double cgal_s = seconds_since(t);
    double tg_kernel = -1, tg_process = -1;
    if (have("tetgen")) {
      const fs::path node = dir / "random.node";
      {
        std::ofstream o(node);
        o.precision(17);
        o << n << " 3 0 0\n";
        for (int i = 0; i < n; ++i)
          o << i + 1 << ' ' << pts[i][0] << ' ' << pts[i][1] << ' ' << pts[i][2] << '\n';
      }
      std::string out;
      tg_process = run("tetgen -NEFV " + node.string(), &out);
      tg_kernel = tetgen_number(out, "Delaunay seconds:");
    }
    // Without TetGen its columns say so instead of printing the −1 of a missing run.
    auto fig = [](double v, const char* fmt) {
      char b[32];
      if (v < 0) return std::string("n/a");
      std::snprintf(b, sizeof b, fmt, v);
      return std::string(b);
    };
    std::printf("| %d | %d | %.3f | %.3f | %s | %s | %.0f | %.2f | %s |\n", n, ntets, ours, cgal_s,
                fig(tg_kernel, "%.3f").c_str(), fig(tg_process, "%.3f").c_str(), ntets / ours,
                cgal_s / ours, fig(tg_kernel < 0 ? -1 : tg_kernel / ours, "%.2f").c_str());
    std::fflush(stdout);
  }
}

struct Case {
  std::string name;
  Surface surface;
  double h;
};

void quality(const std::vector<Case>& cases, const std::string& coadapt, const fs::path& dir) {
  std::printf(
      "\n## Quality meshing, whole processes on the same surface file\n\n"
      "coadapt: `coadapt tetmesh S --size-expr h`; TetGen: `tetgen -pq1.2/15 -a V` with V = "
      "h^3/(6 sqrt 2), the regular tetrahedron of edge h.\n\n");
  std::printf(
      "| case | mesher | s | tets | tets/s | Steiner on surface | dihedral min | "
      "dihedral max | below 10 deg | mean ratio min | mean ratio mean |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  const bool tetgen = have("tetgen");
  for (const auto& c : cases) {
    const fs::path off = dir / (c.name + ".off");
    write_surface(c.surface, off.string());
    const fs::path out = dir / (c.name + "-coadapt.mesh");
    const fs::path json = dir / (c.name + "-coadapt.json");
    std::ostringstream cmd;
    cmd << coadapt << " tetmesh " << off << " --out " << out << " --json " << json
        << " --quiet --size-expr " << c.h;
    const double s = run(cmd.str());
    auto row = [&](const char* who, double sec, const VolumeMesh& m, long steiner) {
      const auto q = tet_quality(m);
      std::printf("| %s | %s | %.2f | %d | %.0f | %ld | %.1f | %.1f | %d | %.3f | %.3f |\n",
                  c.name.c_str(), who, sec, m.n_tetrahedra(), m.n_tetrahedra() / sec, steiner,
                  q.dihedral_min, q.dihedral_max, q.below_10_degrees, q.mean_ratio_min,
                  q.mean_ratio_mean);
    };
    auto surface_steiner = [&](const VolumeMesh& m) {
      // Boundary vertices that are not input vertices.
      std::vector<char> b(m.points.size(), 0);
      for (const auto& t : m.triangles)
        for (const int v : t) b[v] = 1;
      long n = 0;
      for (const char x : b) n += x;
      return n - static_cast<long>(c.surface.points.size());
    };
    if (s < 0) {
      std::printf("| %s | coadapt | failed | | | | | | | | |\n", c.name.c_str());
    } else {
      const VolumeMesh m = read_volume_mesh(out.string());
      row("coadapt", s, m, surface_steiner(m));
    }
    if (tetgen) {
      const double V = c.h * c.h * c.h / (6 * std::sqrt(2.0));
      std::ostringstream tcmd;
      // TetGen's refinement can run away on some inputs: 10 minutes at most.
      tcmd << "cd " << dir << " && timeout 600 tetgen -pq1.2/15 -g -Q -a" << V << ' '
           << off.filename();
      const double ts = run(tcmd.str());
      const fs::path tout = dir / (c.name + ".1.mesh");
      if (ts < 0 || !fs::exists(tout)) {
        std::printf("| %s | TetGen | failed | | | | | | | | |\n", c.name.c_str());
      } else {
        const VolumeMesh m = read_volume_mesh(tout.string());
        row("TetGen", ts, m, surface_steiner(m));
      }
    }
    std::fflush(stdout);
  }
}

void constrained(const std::vector<Case>& cases, const std::string& coadapt, const fs::path& dir) {
  std::printf(
      "\n## Constrained recovery: every input triangle kept as one face\n\n"
      "coadapt: `coadapt tetmesh S --recovery constrained [--size-expr h]`; TetGen: `tetgen -pY "
      "[-a V]` (TetGen's own preserved-surface mode, no quality bound: with -q it adds surface "
      "points). Other vertices: the interior points, from the recovery and from the "
      "refinement; without h coadapt still refines to the input's edge lengths, TetGen does "
      "not (coadapt's report, `steiner_points.interior`, counts the recovery's alone).\n\n");
  std::printf(
      "| case | mesher | s | tets | Steiner on surface | other vertices | dihedral min | "
      "below 10 deg | mean ratio mean |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  const bool tetgen = have("tetgen");
  for (const auto& c : cases) {
    const fs::path off = dir / (c.name + ".off");
    write_surface(c.surface, off.string());
    auto row = [&](const char* who, double sec, const fs::path& file) {
      if (sec < 0 || !fs::exists(file)) {
        std::printf("| %s | %s | failed | | | | | | |\n", c.name.c_str(), who);
        return;
      }
      const VolumeMesh m = read_volume_mesh(file.string());
      const auto q = tet_quality(m);
      // Surface vertices from the tetrahedra (faces of one tetrahedron):
      // TetGen's triangle list is not only the boundary.
      std::map<std::array<int, 3>, int> faces;
      for (const auto& t : m.tetrahedra)
        for (int i = 0; i < 4; ++i) {
          std::array<int, 3> f{t[(i + 1) % 4], t[(i + 2) % 4], t[(i + 3) % 4]};
          std::sort(f.begin(), f.end());
          ++faces[f];
        }
      std::vector<char> b(m.points.size(), 0);
      for (const auto& [f, n] : faces)
        if (n == 1)
          for (const int v : f) b[v] = 1;
      long on = 0;
      for (const char x : b) on += x;
      const long n_in = static_cast<long>(c.surface.points.size());
      std::printf("| %s | %s | %.2f | %d | %ld | %ld | %.2f | %d | %.3f |\n", c.name.c_str(), who,
                  sec, m.n_tetrahedra(), on - n_in, static_cast<long>(m.points.size()) - on,
                  q.dihedral_min, q.below_10_degrees, q.mean_ratio_mean);
    };
    const fs::path out = dir / (c.name + "-constrained.mesh");
    fs::remove(out);
    std::ostringstream cmd;
    cmd << "timeout 120 " << coadapt << " tetmesh " << off << " --out " << out
        << " --recovery constrained --quiet";
    if (c.h > 0) cmd << " --size-expr " << c.h;
    row("coadapt", run(cmd.str()), out);
    if (tetgen) {
      const fs::path tout = dir / (c.name + ".1.mesh");
      fs::remove(tout);
      std::ostringstream tcmd;
      tcmd << "cd " << dir << " && timeout 120 tetgen -pY -g -Q";
      if (c.h > 0) tcmd << " -a" << c.h * c.h * c.h / (6 * std::sqrt(2.0));
      tcmd << ' ' << off.filename();
      row("TetGen", run(tcmd.str()), tout);
    }
    std::fflush(stdout);
  }
}

void growth(const std::vector<double>& sizes, const std::string& coadapt, const fs::path& dir) {
  std::printf("\n## Growth: `coadapt tetmesh` on the unit sphere from 10^4 to 10^7 tetrahedra\n\n");
  std::printf("| h | s | tets | tets/s | peak RSS MB | dihedral min | mean ratio mean |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  const fs::path off = dir / "growth-sphere.off";
  write_surface(test::sphere_surface({0, 0, 0}, 1, 3), off.string());
  for (const double h : sizes) {
    const fs::path out = dir / "growth.mesh", json = dir / "growth.json";
    // GNU time reports the peak resident set (Debian package `time`).
    const bool timed = fs::exists("/usr/bin/time");
    std::ostringstream cmd;
    cmd << (timed ? "/usr/bin/time -f %M " : "") << coadapt << " tetmesh " << off << " --out "
        << out << " --json " << json << " --quiet --size-expr " << h;
    std::string text;
    const double s = run(cmd.str(), &text);
    if (s < 0) {
      std::printf("| %g | failed | | | | | |\n", h);
      continue;
    }
    const double rss_kb = timed && text.size() > 1
                              ? std::atof(text.c_str() + (text.rfind('\n', text.size() - 2) + 1))
                              : -1024;
    const VolumeMesh m = read_volume_mesh(out.string());
    const auto q = tet_quality(m);
    std::printf("| %g | %.2f | %d | %.0f | %.0f | %.1f | %.3f |\n", h, s, m.n_tetrahedra(),
                m.n_tetrahedra() / s, rss_kb / 1024, q.dihedral_min, q.mean_ratio_mean);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> points = {1e5, 1e6}, sizes = {0.1, 0.05, 0.025};
  std::string coadapt = COADAPT_BINARY;
  bool quick = false, peers = true, constrained_only = false;
  std::vector<double> growth_sizes;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--points" && i + 1 < argc)
      points = parse_list(argv[++i]);
    else if (a == "--sizes" && i + 1 < argc)
      sizes = parse_list(argv[++i]);
    else if (a == "--coadapt" && i + 1 < argc)
      coadapt = argv[++i];
    else if (a == "--quick")
      quick = true;
    else if (a == "--constrained-only")
      constrained_only = true;
    else if (a == "--no-peers")
      peers = false;
    else if (a == "--growth" && i + 1 < argc)
      growth_sizes = parse_list(argv[++i]);
    else {
      std::fprintf(stderr,
                   "usage: bench_tetmesh [--points N,...] [--sizes h,...] [--coadapt PATH] "
                   "[--quick] [--no-peers] [--growth h,h,...] [--constrained-only]\n");
      return 1;
    }
  }
  if (quick) points = {2e4}, sizes = {0.2};
  g_peers = peers;
  const fs::path dir = fs::temp_directory_path() / "bench_tetmesh";
  fs::create_directories(dir);
  std::printf("# bench_tetmesh (TetGen %s)\n", have("tetgen") ? "found" : "not on the PATH");
  if (!constrained_only) kernel(points, dir);
  std::vector<Case> cases;
  for (const double h : sizes) {
    char name[64];
    // No dot in the name: TetGen names its output after the first one.
    std::snprintf(name, sizeof name, "sphere-h%03d", static_cast<int>(std::lround(h * 1000)));
    cases.push_back({name, test::sphere_surface({0, 0, 0}, 1, 3), h});
  }
  cases.push_back({"torus", test::torus_surface(1, 0.3, 64, 24), quick ? 0.15 : 0.05});
  cases.push_back({"cube-8-inclusions", test::cube_with_inclusions(), quick ? 0.15 : 0.04});
  if (!quick)
    for (const int n : {4, 8})
      cases.push_back({"chazelle-" + std::to_string(n), test::chazelle_surface(n), 0.1});
  if (!constrained_only) quality(cases, coadapt, dir);
  std::vector<Case> kept{{"schoenhardt", test::schoenhardt_surface(), 0},
                         {"sphere-constrained", test::sphere_surface({0, 0, 0}, 1, 3), 0.1},
                         {"torus-constrained", test::torus_surface(1, 0.3, 64, 24), 0.05}};
  for (const int n : quick ? std::vector<int>{4} : std::vector<int>{4, 8, 16, 32})
    kept.push_back({"chazelle-" + std::to_string(n) + "-kept", test::chazelle_surface(n), 0});
  constrained(kept, coadapt, dir);
  if (!growth_sizes.empty()) growth(growth_sizes, coadapt, dir);
  return 0;
}
