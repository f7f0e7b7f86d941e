// The problem file: one table declares every entry (default, range,
// documentation) and maps it onto the Options structs. The syntax is deal.II
// ParameterHandler's (`subsection`, `set key = value`, `end`, `#` comments,
// `\` continuation lines) and its JSON layout; it is read here rather than
// by deal.II so that the mesh commands that read problem files need not load
// deal.II's two hundred shared libraries (a quarter of a second) to do it.
#include "coadapt/solver/parameters.hpp"

#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <type_traits>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/expression.hpp"
#include "coadapt/mesh/volume_domain.hpp"

namespace coadapt {

namespace {

using detail::trim;

enum class Kind { Text, Double, Integer, Selection, Bool };

/// An entry's member of ProblemFile: read from the handler, and written as
/// text (its default is the text of a default-constructed ProblemFile's:
/// the option structs' in-class defaults are the only defaults).
struct Binding {
  std::function<void(ProblemFile&, const std::string&)>
      apply;  ///< from a value its pattern accepted
  std::function<std::string(const ProblemFile&)> text;
};

struct Entry {
  const char* section;
  const char* key;
  Kind kind;
  double lo, hi;          // Double / Integer range
  const char* selection;  // Selection "a|b|c"
  const char* doc;
  Binding binding;
  std::string default_value() const { return binding.text(ProblemFile{}); }
};

std::string to_text(const std::string& v) { return v; }
std::string to_text(bool v) { return v ? "true" : "false"; }
std::string to_text(int v) { return std::to_string(v); }
std::string to_text(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
std::string to_text(SolverType v) { return to_string(v); }

void assign(std::string& m, const std::string& v) { m = v; }
void assign(double& m, const std::string& v) { m = std::strtod(v.c_str(), nullptr); }
void assign(int& m, const std::string& v) {
  m = static_cast<int>(std::strtol(v.c_str(), nullptr, 10));
}
void assign(bool& m, const std::string& v) { m = v == "true" || v == "yes"; }
void assign(SolverType& m, const std::string& v) { m = parse_solver_type(v); }

/// Binds an entry to the member `member(file)` returns a reference to.
template <typename F>
Binding bind(F member) {
  return {[member](ProblemFile& f, const std::string& v) { assign(member(f), v); },
          [member](const ProblemFile& f) { return to_text(member(const_cast<ProblemFile&>(f))); }};
}

constexpr double inf = 1e300;

const std::vector<Entry>& entries() {
  static const std::vector<Entry> table = [] {
    using PF = ProblemFile;
    std::vector<Entry> t;
    auto add = [&](Entry e) { t.push_back(std::move(e)); };
    // Problem
    add({"Problem", "domain", Kind::Text, 0, 0, nullptr,
         "2D: square(x0,x1,y0,y1) | lshape | square_with_hole(x0,x1,y0,y1,hx0,hx1,hy0,hy1) | "
         "disc(cx,cy,r) | annulus(cx,cy,r1,r2) | FILE.poly | FILE.mesh | FILE.msh; 3D: "
         "box(x0,x1,y0,y1,z0,z1) | ball(cx,cy,cz,r) | a closed surface FILE.off | FILE.stl | "
         "FILE.mesh (meshed by tetmesh) | a tetrahedral FILE.mesh | FILE.msh",
         bind([](PF & f) -> auto& { return f.problem.domain; })});
    add({"Problem", "constants", Kind::Text, 0, 0, nullptr,
         "name=value list usable in every expression (values may use earlier constants and pi)",
         bind([](PF & f) -> auto& { return f.problem.constants; })});
    add({"Problem", "definitions", Kind::Text, 0, 0, nullptr,
         "name = expression list of named sub-expressions of x, y, usable in every expression "
         "below (each may use "
         "the names before it; a comma inside parentheses belongs to its expression)",
         bind([](PF & f) -> auto& { return f.problem.definitions; })});
    add({"Problem", "diffusion", Kind::Text, 0, 0, nullptr,
         "K: one expression (isotropic) or K11; K12; K22 (SPD tensor), muParser syntax in x, y; "
         "in 3D K11; K12; K13; K22; K23; K33 in x, y, z",
         bind([](PF & f) -> auto& { return f.problem.diffusion; })});
    add({"Problem", "reaction", Kind::Text, 0, 0, nullptr, "reaction coefficient c >= 0",
         bind([](PF & f) -> auto& { return f.problem.reaction; })});
    add({"Problem", "rhs", Kind::Text, 0, 0, nullptr, "right-hand side f",
         bind([](PF & f) -> auto& { return f.problem.rhs; })});
    add({"Problem", "exact solution", Kind::Text, 0, 0, nullptr,
         "exact solution u (empty when unknown): enables error norms and rates",
         bind([](PF & f) -> auto& { return f.problem.exact_solution; })});
    add({"Problem", "exact gradient", Kind::Text, 0, 0, nullptr,
         "ux; uy (3D: ux; uy; uz; optional; otherwise differentiated numerically from the exact "
         "solution)",
         bind([](PF & f) -> auto& { return f.problem.exact_gradient; })});
    add({"Problem", "dirichlet markers", Kind::Text, 0, 0, nullptr,
         "all | none | comma list of boundary markers with Dirichlet data",
         bind([](PF & f) -> auto& { return f.problem.dirichlet_markers; })});
    add({"Problem", "dirichlet value", Kind::Text, 0, 0, nullptr,
         "Dirichlet data g (default: the exact solution, or 0 without one)",
         bind([](PF & f) -> auto& { return f.problem.dirichlet_value; })});
    add({"Problem", "neumann markers", Kind::Text, 0, 0, nullptr,
         "comma list of boundary markers with Neumann data (others without Dirichlet data get K "
         "grad u . n = 0)",
         bind([](PF & f) -> auto& { return f.problem.neumann_markers; })});
    add({"Problem", "neumann value", Kind::Text, 0, 0, nullptr, "Neumann data K grad u . n",
         bind([](PF & f) -> auto& { return f.problem.neumann_value; })});
    add({"Problem", "solution bounds", Kind::Text, 0, 0, nullptr,
         "lo, hi: bounds the exact solution obeys (maximum principle); u_h outside them is counted",
         bind([](PF & f) -> auto& { return f.problem.solution_bounds; })});
    // Discretization
    add({"Discretization", "degree", Kind::Selection, 0, 0, "1|2",
         "polynomial degree of the FE_SimplexP Lagrange element",
         bind([](PF & f) -> auto& { return f.discretization.degree; })});
    // Mesh
    add({"Mesh", "initial size", Kind::Double, 0, inf, nullptr,
         "longest edge of the initial CGAL quality mesh (> 0)",
         bind([](PF & f) -> auto& { return f.mesh.initial_size; })});
    add({"Mesh", "ridge angle", Kind::Double, 0, 180, nullptr,
         "degrees: where the boundary turns by more, or markers meet, a vertex is a corner; "
         "elsewhere it is a point of a smooth curve that remeshing follows",
         bind([](PF & f) -> auto& { return f.mesh.ridge_angle; })});
    // Adaptation
    add({"Adaptation", "cycles", Kind::Integer, 1, 100, nullptr,
         "number of cycles (solve: cycle k has k uniform refinements)",
         bind([](PF & f) -> auto& { return f.adaptation.cycles; })});
    add({"Adaptation", "initial complexity", Kind::Double, 0, inf, nullptr,
         "target vertex count of the first adapted mesh",
         bind([](PF & f) -> auto& { return f.adaptation.initial_complexity; })});
    add({"Adaptation", "complexity growth", Kind::Double, 1, inf, nullptr,
         "factor of the target vertex count from one cycle to the next",
         bind([](PF & f) -> auto& { return f.adaptation.complexity_growth; })});
    add({"Adaptation", "norm", Kind::Selection, 0, 0, "L2|H1|Linf",
         "error norm the metric is optimal for",
         bind([](PF & f) -> auto& { return f.adaptation.norm; })});
    add({"Adaptation", "hessian recovery", Kind::Selection, 0, 0, "least-squares|l2-projection",
         "Hessian recovery method",
         bind([](PF & f) -> auto& { return f.adaptation.hessian_recovery; })});
    add({"Adaptation", "h min", Kind::Double, 0, inf, nullptr, "smallest edge length",
         bind([](PF & f) -> auto& { return f.adaptation.h_min; })});
    add({"Adaptation", "h max", Kind::Double, 0, inf, nullptr, "largest edge length",
         bind([](PF & f) -> auto& { return f.adaptation.h_max; })});
    add({"Adaptation", "max anisotropy", Kind::Double, 1, inf, nullptr,
         "largest ratio of the metric's principal sizes",
         bind([](PF & f) -> auto& { return f.adaptation.max_anisotropy; })});
    add({"Adaptation", "gradation", Kind::Double, 1, inf, nullptr,
         "largest growth of the size per unit metric length",
         bind([](PF & f) -> auto& { return f.adaptation.gradation; })});
    add({"Adaptation", "estimator", Kind::Selection, 0, 0, "zz|residual",
         "error estimator reported as the estimate (both are computed)",
         bind([](PF & f) -> auto& { return f.adaptation.estimator; })});
    add({"Adaptation", "gradient recovery", Kind::Selection, 0, 0, "ppr|averaging",
         "recovered gradient of the ZZ estimator: polynomial-preserving fit or ZZ patch averaging",
         bind([](PF & f) -> auto& { return f.adaptation.gradient_recovery; })});
    add({"Adaptation", "acvt iterations", Kind::Integer, 0, 1000, nullptr,
         "ACVT (L-BFGS) iterations after remeshing each cycle",
         bind([](PF & f) -> auto& { return f.adaptation.acvt_iterations; })});
    add({"Adaptation", "exact count tolerance", Kind::Double, 0, 0.25, nullptr,
         "when a cycle's mesh ends within this share of its target count, split or collapse edges "
         "to exactly "
         "the target (0: counts as they come)",
         bind([](PF & f) -> auto& { return f.adaptation.exact_count_tolerance; })});
    add({"Adaptation", "estimator grading", Kind::Bool, 0, 0, nullptr,
         "raise the metric where an element's residual indicator is far above the mean "
         "(singularities the recovered Hessian under-resolves), accumulated over the cycles",
         bind([](PF & f) -> auto& { return f.adaptation.estimator_grading; })});
    // Co-adaptation
    add({"Co-adaptation", "enabled", Kind::Bool, 0, 0, nullptr,
         "feed solver cost back into the mesh (false: error-driven metric only)",
         bind([](PF & f) -> auto& { return f.coadaptation.enabled; })});
    add({"Co-adaptation", "target iterations", Kind::Integer, 1, 100000, nullptr,
         "AMG-PCG iteration count the policy aims at",
         bind([](PF & f) -> auto& { return f.coadaptation.target_iterations; })});
    add({"Co-adaptation", "initial alignment", Kind::Double, 0, 1, nullptr,
         "K^-1 alignment weight w of the first adapted mesh (the policy changes it from there)",
         bind([](PF & f) -> auto& { return f.coadaptation.initial_alignment; })});
    add({"Co-adaptation", "feedback", Kind::Bool, 0, 0, nullptr,
         "let the policy change the targets from the solver's measurements (false: keep the "
         "initial ones; ablation)",
         bind([](PF & f) -> auto& { return f.coadaptation.feedback; })});
    add({"Co-adaptation", "compare", Kind::Bool, 0, 0, nullptr,
         "adapt: also run the error-only loop (into OUTPUT/error-only) for the work-precision plot",
         bind([](PF & f) -> auto& { return f.coadaptation.compare; })});
    add({"Co-adaptation", "min quality", Kind::Double, 0, 1, nullptr,
         "smallest metric element quality the policy accepts before it spends more ACVT iterations",
         bind([](PF & f) -> auto& { return f.coadaptation.min_quality; })});
    add({"Co-adaptation", "warm start", Kind::Bool, 0, 0, nullptr,
         "start the solver from the previous cycle's solution (nested iteration)",
         bind([](PF & f) -> auto& { return f.coadaptation.warm_start; })});
    add({"Co-adaptation", "stopping share", Kind::Double, 0, 1, nullptr,
         "balanced stopping: end each AMG-PCG solve once the algebraic error (estimated in the "
         "energy norm, "
         "bounded in the adaptation norm) is at most this share of the discretization error "
         "predicted from the "
         "previous cycle (0: solve to Solver/tolerance)",
         bind([](PF & f) -> auto& { return f.coadaptation.stopping_share; })});
    add({"Co-adaptation", "baseline", Kind::Selection, 0, 0, "fair|naive",
         "the error-only loop's solver practice: fair = the co-adapted loop's warm start and "
         "balanced stopping "
         "(only the mesh-shape and AMG feedback differ); naive = cold start, solve to "
         "Solver/tolerance",
         bind([](PF & f) -> auto& { return f.coadaptation.baseline; })});
    add({"Co-adaptation", "cg diagnostic iterations", Kind::Integer, 0, 10000000, nullptr,
         "iteration limit of the CG-Jacobi diagnostic solve on each cycle's matrix (0: skip it)",
         bind([](PF & f) -> auto& { return f.coadaptation.cg_diagnostic_iterations; })});
    // Solver
    add({"Solver", "type", Kind::Selection, 0, 0, "amg-pcg|cg-jacobi|cg-ic|direct",
         "linear solver: Hypre BoomerAMG-PCG, Eigen CG with Jacobi or incomplete Cholesky, sparse "
         "direct",
         bind([](PF & f) -> auto& { return f.solver.type; })});
    add({"Solver", "tolerance", Kind::Double, 0, 1, nullptr,
         "relative residual ||b - Ax|| / ||b|| to reach",
         bind([](PF & f) -> auto& { return f.solver.tolerance; })});
    add({"Solver", "max iterations", Kind::Integer, 1, 10000000, nullptr, "iteration limit",
         bind([](PF & f) -> auto& { return f.solver.max_iterations; })});
    add({"Solver", "amg strong threshold", Kind::Double, 0, 1, nullptr,
         "BoomerAMG strength threshold (a 3D problem that does not set it gets 0.6)",
         bind([](PF & f) -> auto& { return f.solver.amg.strong_threshold; })});
    add({"Solver", "amg coarsening", Kind::Selection, 0, 0, "HMIS|PMIS|Falgout|CLJP",
         "BoomerAMG coarsening", bind([](PF & f) -> auto& { return f.solver.amg.coarsening; })});
    add({"Solver", "amg interpolation", Kind::Selection, 0, 0, "ext+i|classical|standard|ext",
         "BoomerAMG interpolation",
         bind([](PF & f) -> auto& { return f.solver.amg.interpolation; })});
    add({"Solver", "amg pmax", Kind::Integer, 0, 100, nullptr,
         "BoomerAMG interpolation truncation: elements per row (0: none)",
         bind([](PF & f) -> auto& { return f.solver.amg.p_max; })});
    add({"Solver", "amg smoother", Kind::Selection, 0, 0,
         "hybrid-sym-gs|l1-sym-gs|l1-jacobi|jacobi", "BoomerAMG smoother (symmetric, for PCG)",
         bind([](PF & f) -> auto& { return f.solver.amg.smoother; })});
    add({"Solver", "amg aggressive levels", Kind::Integer, 0, 10, nullptr,
         "BoomerAMG levels of aggressive coarsening",
         bind([](PF & f) -> auto& { return f.solver.amg.aggressive_levels; })});
    add({"Solver", "amg sweeps", Kind::Integer, 1, 10, nullptr,
         "BoomerAMG smoother sweeps per level",
         bind([](PF & f) -> auto& { return f.solver.amg.sweeps; })});
    // Output
    add({"Output", "vtu", Kind::Bool, 0, 0, nullptr, "write cycle-K.vtu files",
         bind([](PF & f) -> auto& { return f.output.vtu; })});
    add({"Output", "plots", Kind::Bool, 0, 0, nullptr, "write convergence.svg and mesh-K.svg",
         bind([](PF & f) -> auto& { return f.output.plots; })});
    return t;
  }();
  return table;
}

const Entry* find_entry(const std::string& section, const std::string& key) {
  for (const auto& e : entries())
    if (section == e.section && key == e.key) return &e;
  return nullptr;
}

/// The pattern an entry's values must match, as messages name it.
std::string pattern_text(const Entry& e) {
  switch (e.kind) {
    case Kind::Text:
      return "any text";
    case Kind::Double:
      return detail::concat("a real number in [", e.lo, ", ",
                            e.hi >= inf ? std::string("inf)") : detail::concat(e.hi, "]"));
    case Kind::Integer:
      return detail::concat("an integer in [", e.lo, ", ", e.hi, "]");
    case Kind::Selection:
      return std::string("one of ") + e.selection;
    case Kind::Bool:
      return "true|false";
  }
  return "";
}

/// Whether `v` (trimmed) matches the entry's pattern, as deal.II's Patterns
/// decide: a whole number in range, one of the choices, true/false/yes/no.
bool matches(const Entry& e, const std::string& v) {
  switch (e.kind) {
    case Kind::Text:
      return true;
    case Kind::Double: {
      std::istringstream in(v);
      double d;
      in >> d;
      return !in.fail() && in.eof() && d >= e.lo && d <= e.hi;
    }
    case Kind::Integer: {
      std::istringstream in(v);
      long d;
      in >> d;
      return !in.fail() && in.eof() && d >= e.lo && d <= e.hi;
    }
    case Kind::Selection: {
      std::istringstream choices(e.selection);
      std::string c;
      while (std::getline(choices, c, '|'))
        if (c == v) return true;
      return false;
    }
    case Kind::Bool:
      return v == "true" || v == "false" || v == "yes" || v == "no";
  }
  return false;
}

/// Every entry's value as text, keyed "Section/key": the defaults, then what
/// the file and the overrides set, each checked against its pattern.
class Values {
 public:
  Values() {
    for (const auto& e : entries()) values_[path(e)] = e.default_value();
  }
  /// Sets an entry; `where` prefixes the messages ("file:line: ").
  void set(const std::string& where, const std::string& section, const std::string& key,
           const std::string& value) {
    const Entry* e = find_entry(section, key);
    COADAPT_CHECK(e, where, "No entry with name <", key, "> was declared in the subsection <",
                  section, ">");
    const std::string v = trim(value);
    COADAPT_CHECK(matches(*e, v), where, "The entry value ", v, " for the entry named ", key,
                  " does not match the given pattern: ", pattern_text(*e));
    values_[path(*e)] = v;
    set_.insert(path(*e));
  }
  /// Whether the file or an override set the entry (else it has its default).
  bool was_set(const std::string& path) const { return set_.count(path) > 0; }
  const std::string& get(const Entry& e) const { return values_.at(path(e)); }

  static std::string path(const Entry& e) { return std::string(e.section) + "/" + e.key; }

 private:
  std::map<std::string, std::string> values_;
  std::set<std::string> set_;
};

bool is_section(const std::string& name) {
  for (const auto& e : entries())
    if (name == e.section) return true;
  return false;
}

/// ParameterHandler's text syntax.
void parse_prm(Values& values, std::istream& in, const std::string& name) {
  std::string line, section;
  bool in_section = false;
  int number = 0;
  while (std::getline(in, line)) {
    const int first = ++number;
    // `\` at the end of a line continues it on the next.
    std::string joined = line;
    while (!joined.empty() && joined.back() == '\\' && std::getline(in, line)) {
      joined.pop_back();
      joined += trim(line);
      ++number;
    }
    const auto hash = joined.find('#');
    if (hash != std::string::npos) joined.erase(hash);
    const std::string text = trim(joined);
    if (text.empty()) continue;
    const std::string where = detail::concat(name, ":", first, ": ");
    const auto word = text.substr(0, text.find_first_of(" \t"));
    const std::string rest = trim(text.substr(word.size()));
    if (word == "subsection") {
      COADAPT_CHECK(!in_section, where, "subsection <", rest, "> inside subsection <", section,
                    "> (problem files have one level)");
      COADAPT_CHECK(is_section(rest), where, "There is no subsection with name <", rest, ">");
      section = rest;
      in_section = true;
    } else if (word == "end") {
      COADAPT_CHECK(in_section, where, "'end' without a subsection");
      in_section = false;
    } else if (word == "set") {
      const auto eq = rest.find('=');
      COADAPT_CHECK(eq != std::string::npos, where, "expected 'set key = value', found '", text,
                    "'");
      COADAPT_CHECK(in_section, where, "'set' outside a subsection");
      values.set(where, section, trim(rest.substr(0, eq)), rest.substr(eq + 1));
    } else {
      throw InputError(
          detail::concat(where, "expected 'subsection', 'set' or 'end', found '", text, "'"));
    }
  }
  COADAPT_CHECK(!in_section, name, ": subsection <", section, "> has no 'end'");
}

/// ParameterHandler's JSON layout: {"Section": {"key": "value", ...}, ...}.
void parse_json(Values& values, std::istream& in, const std::string& name) {
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(detail::concat(name, ": not valid JSON: ", e.what()));
  }
  COADAPT_CHECK(j.is_object(), name, ": expected an object of subsections");
  for (const auto& [section, keys] : j.items()) {
    COADAPT_CHECK(is_section(section) && keys.is_object(), name,
                  ": There is no subsection with name <", section, ">");
    for (const auto& [key, value] : keys.items()) {
      COADAPT_CHECK(value.is_string() || value.is_number() || value.is_boolean(), name, ": ",
                    section, "/", key, ": expected a string, a number or a boolean");
      values.set(name + ": ", section, key,
                 value.is_string() ? value.get<std::string>() : value.dump());
    }
  }
}

/// Applies "Subsection/key=value".
void apply_override(Values& values, const std::string& item) {
  const auto eq = item.find('=');
  COADAPT_CHECK(eq != std::string::npos, "--set '", item, "': expected Subsection/key=value");
  const std::string path = item.substr(0, eq), value = item.substr(eq + 1);
  const auto slash = path.rfind('/');
  COADAPT_CHECK(slash != std::string::npos, "--set '", item, "': expected Subsection/key=value");
  const std::string section = path.substr(0, slash), key = path.substr(slash + 1);
  COADAPT_CHECK(find_entry(section, key), "--set '", item, "': unknown parameter '", path,
                "' (coadapt --print-parameters lists them)");
  const Entry& e = *find_entry(section, key);
  COADAPT_CHECK(matches(e, trim(value)), "--set '", item, "': The string <", trim(value),
                "> does not match the pattern: ", pattern_text(e));
  values.set("--set '" + item + "': ", section, key, value);
}

ProblemFile extract(const Values& values, const std::string& name) {
  ProblemFile f;
  for (const auto& e : entries()) {
    e.binding.apply(f, values.get(e));
    f.entries.emplace_back(Values::path(e), values.get(e));
  }
  auto where = [&](const char* key) { return detail::concat(name, ": ", key); };
  COADAPT_CHECK(f.mesh.initial_size > 0, where("Mesh/initial size"), " = ", f.mesh.initial_size,
                " must be > 0");
  COADAPT_CHECK(f.adaptation.h_min > 0, where("Adaptation/h min"), " = ", f.adaptation.h_min,
                " must be > 0");
  COADAPT_CHECK(f.adaptation.h_min < f.adaptation.h_max, where("Adaptation/h min"), " = ",
                f.adaptation.h_min, " must be smaller than h max = ", f.adaptation.h_max);
  COADAPT_CHECK(f.adaptation.initial_complexity > 0, where("Adaptation/initial complexity"), " = ",
                f.adaptation.initial_complexity, " must be > 0");
  COADAPT_CHECK(f.adaptation.initial_complexity <= 5e7, where("Adaptation/initial complexity"),
                " = ", f.adaptation.initial_complexity, " exceeds the limit 5e7 vertices");
  COADAPT_CHECK(f.solver.tolerance > 0, where("Solver/tolerance"), " = ", f.solver.tolerance,
                " must be > 0");
  COADAPT_CHECK(f.solver.amg.strong_threshold > 0 && f.solver.amg.strong_threshold < 1,
                where("Solver/amg strong threshold"), " = ", f.solver.amg.strong_threshold,
                " must lie in (0, 1)");
  return f;
}

ProblemFile parse(const std::function<void(Values&)>& read, const std::string& name,
                  const std::string& base_dir, const std::vector<std::string>& overrides) {
  Values values;
  read(values);
  for (const auto& o : overrides) apply_override(values, o);
  ProblemFile f = extract(values, name);
  // The domain first (a .mesh or .msh file is read later, by the driver).
  const std::string& domain = f.problem.domain;
  const auto ends_with = [&](const char* ext) {
    const std::size_t n = std::strlen(ext);
    return domain.size() >= n && domain.compare(domain.size() - n, n, ext) == 0;
  };
  try {
    if (is_volume_domain(domain, base_dir)) {
      check_volume_domain(domain, base_dir);
      f.problem.dimension = 3;
      const std::string threshold = "Solver/amg strong threshold";
      if (!values.was_set(threshold)) {
        f.solver.amg.strong_threshold = AmgOptions::strong_threshold_3d;
        for (auto& [key, value] : f.entries)
          if (key == threshold) value = detail::concat(AmgOptions::strong_threshold_3d);
      }
    } else if (!ends_with(".mesh") && !ends_with(".msh")) {
      parse_domain(domain, base_dir);
    }
  } catch (const InputError& e) {
    throw InputError(detail::concat(name, ": Problem/domain: ", e.what()));
  }
  // Compile the expressions now so that a bad one is reported before any work.
  try {
    const Problem check(f.problem);
  } catch (const InputError& e) {
    throw InputError(detail::concat(name, ": ", e.what()));
  }
  return f;
}

}  // namespace

ProblemFile read_problem_file(const std::string& path, const std::vector<std::string>& overrides) {
  namespace fs = std::filesystem;
  COADAPT_CHECK(fs::exists(path), path, ": no such file");
  COADAPT_CHECK(fs::is_regular_file(path), path, ": not a regular file");
  std::ifstream in(path);
  COADAPT_CHECK(in.good(), path, ": cannot open for reading");
  const bool json = fs::path(path).extension() == ".json";
  ProblemFile f = parse(
      [&](Values& values) {
        if (json)
          parse_json(values, in, path);
        else
          parse_prm(values, in, path);
      },
      path, fs::path(path).has_parent_path() ? fs::path(path).parent_path().string() : ".",
      overrides);
  f.path = path;
  f.base_dir = fs::path(path).has_parent_path() ? fs::path(path).parent_path().string() : ".";
  return f;
}

ProblemFile parse_problem_text(const std::string& text, const std::string& name,
                               const std::vector<std::string>& overrides) {
  ProblemFile f = parse(
      [&](Values& values) {
        std::istringstream in(text);
        parse_prm(values, in, name);
      },
      name, ".", overrides);
  f.path = "";
  f.base_dir = ".";
  return f;
}

std::vector<std::pair<std::string, std::string>> parameter_values(const ProblemFile& file) {
  std::vector<std::pair<std::string, std::string>> values;
  for (const auto& e : entries())
    values.emplace_back(std::string(e.section) + "/" + e.key, e.binding.text(file));
  return values;
}

std::string parameter_documentation() {
  // Problem-file syntax, so the listing itself is a valid problem file.
  std::ostringstream out;
  out << "# coadapt problem-file parameters: default values, ranges and documentation.\n"
         "# Expressions are muParser syntax in x, y with pi, the constants, and a ? b : c.\n";
  std::string current;
  for (const auto& e : entries()) {
    if (current != e.section) {
      if (!current.empty()) out << "end\n";
      out << "\nsubsection " << e.section << "\n";
      current = e.section;
    }
    std::string range;
    switch (e.kind) {
      case Kind::Text:
        range = "text";
        break;
      case Kind::Double:
        range = detail::concat("real in [", e.lo, ", ",
                               e.hi >= inf ? std::string("inf)") : detail::concat(e.hi, "]"));
        break;
      case Kind::Integer:
        range = detail::concat("integer in [", e.lo, ", ", e.hi, "]");
        break;
      case Kind::Selection:
        range = std::string("one of ") + e.selection;
        break;
      case Kind::Bool:
        range = "true|false";
        break;
    }
    out << "  # " << e.doc << "\n  # range: " << range << "\n  set " << e.key << " = "
        << e.default_value() << "\n";
  }
  if (!current.empty()) out << "end\n";
  return out.str();
}

}  // namespace coadapt
