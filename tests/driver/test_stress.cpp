// Stress: extreme metrics either complete with a valid mesh or fail cleanly
// (status 1 or 2, one line naming the fault, no partial output), and always
// within a time bound (the child is killed past it: status 137 fails).
// Target complexities 10 … 10⁶ vertices; COADAPT_STRESS_MAX_VERTICES caps
// the largest (the sanitizer build sets 10⁵: ASan makes 10⁶ a 5-minute run).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "coadapt/mesh/io.hpp"
#include "driver_util.hpp"

using namespace coadapt;
using namespace coadapt::test;

namespace {

constexpr int kTimeBound = 900;  // seconds per run, far above the normal build's longest (≈ 60 s)

struct Case {
  std::string name, args;
  double vertices = 0;  ///< the requested count (0: none)
};

/// Runs `remesh` and checks the outcome is clean: returns the status.
int run_case(const fs::path& dir, const Case& c) {
  SCOPED_TRACE(c.name + ": remesh " + c.args);
  const std::string out = c.name + ".mesh";
  const Outcome r = run_coadapt(
      dir,
      "remesh --mesh in.mesh " + c.args + " --out " + out + " --json " + c.name + ".json --quiet",
      kTimeBound);
  EXPECT_TRUE(r.status == 0 || r.status == 1 || r.status == 2)
      << "status " << r.status << (r.status == 137 ? " (killed at the time bound)" : "") << "\n"
      << r.err;
  if (r.status == 1) {
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / out)) << "output written for refused input";
  } else if (r.status == 0 || r.status == 2) {
    const Mesh m = read_medit_mesh((dir / out).string());  // validates
    const auto j = nlohmann::json::parse(slurp(dir / (c.name + ".json")));
    EXPECT_EQ(j["inverted"], 0);
    EXPECT_EQ(j["n_vertices"].get<int>(), m.n_vertices());
    // The count: exactly the one asked (remesh corrects the scale from the
    // achieved count, then splits or collapses the last few %), unless the
    // metric could not be realised (status 2).
    if (c.vertices >= 10 && r.status == 0) {
      EXPECT_EQ(m.n_vertices(), std::lround(c.vertices)) << c.name;
    }
  }
  return r.status;
}

double max_vertices() {
  const char* cap = std::getenv("COADAPT_STRESS_MAX_VERTICES");
  return cap ? std::atof(cap) : 1e6;
}

}  // namespace

TEST(Stress, ComplexitiesFromTenToAMillion) {
  const auto dir = temp_dir();
  ASSERT_EQ(run_coadapt(dir, "mesh " + problem("poisson") + " --out in.mesh").status, 0);
  // A smooth anisotropic metric (aspect up to 10, rotating), scaled to N vertices.
  const std::string metric = " --size-expr '0.05*(1+x); 0.05*(1+x)/(1+9*y); x+y' --acvt 5";
  for (double n = 10; n <= max_vertices(); n *= 10) {
    const Case c{"n" + std::to_string(static_cast<long>(n)),
                 metric + " --vertices " + std::to_string(static_cast<long>(n)), n};
    const int status = run_case(dir, c);
    if (n >= 1000) {
      EXPECT_EQ(status, 0) << c.name;  // ordinary sizes must simply work
    }
  }
}

TEST(Stress, ExtremeAnisotropyAndTinySizes) {
  const auto dir = temp_dir();
  ASSERT_EQ(run_coadapt(dir, "mesh " + problem("poisson") + " --out in.mesh").status, 0);
  // Refused: exit 1 before any work. Meshed: a valid mesh of exactly the
  // count asked. Degraded: the remesher says it could not reach the metric
  // (exit 2) and writes its best valid mesh — anisotropy 10⁶ across the
  // domain and a 10⁻⁹ line singularity are not meshed to the metric yet.
  enum class Expect { Refused, Meshed, Degraded };
  struct Extreme {
    Case c;
    Expect expect;
  };
  const std::vector<Extreme> cases = {
      // Anisotropy 10⁶, scaled to 2000 vertices: the long size is far beyond the domain.
      {{"aniso_scaled", "--size-expr '1e-4; 100; 0.3' --vertices 2000", 2000}, Expect::Degraded},
      // Anisotropy 10⁶ varying in direction, bounded by --max-anisotropy 1e6 and --hmin 1e-9.
      {{"aniso_rotating",
        "--size-expr '1e-3; 1e3; 6*x*y' --hmin 1e-9 --max-anisotropy 1e6 --vertices 3000", 3000},
       Expect::Degraded},
      // Anisotropy 10⁶ unscaled: 10⁸ vertices are refused up front.
      {{"aniso_refused", "--size-expr '1e-7; 0.1; 0'", 0}, Expect::Refused},
      // h_min = 1e-9 at a line singularity: refused unscaled, meshed when scaled.
      {{"hmin_refused", "--size-expr '1e-9+abs(x-0.5); 1e-9+abs(x-0.5); 0' --hmin 1e-9", 0},
       Expect::Refused},
      {{"hmin_scaled",
        "--size-expr '1e-9+abs(x-0.5); 1e-9+abs(x-0.5); 0' --hmin 1e-9 --vertices 4000", 4000},
       Expect::Degraded},
      // Gradation of a 1e-9 point source.
      {{"hmin_graded",
        "--size-expr '1e-9+0.1*sqrt((x-0.3)^2+(y-0.6)^2); 1e-9+0.1*sqrt((x-0.3)^2+(y-0.6)^2); 0' "
        "--hmin 1e-9 --gradation 1.5 --vertices 5000",
        5000},
       Expect::Meshed},
  };
  for (const auto& [c, expect] : cases) {
    const int status = run_case(dir, c);
    // run_case checks the mesh written (valid, no inverted triangle) and,
    // on status 0, the count.
    EXPECT_EQ(status, expect == Expect::Refused ? 1 : expect == Expect::Meshed ? 0 : 2) << c.name;
    if (expect == Expect::Degraded) {
      EXPECT_TRUE(fs::exists(dir / (c.name + ".mesh")))
          << c.name << ": the best valid mesh is written";
    }
  }
}
