// Hand-written SVG: a few hundred lines of text need no plotting library, and
// the files stay deterministic (no timestamps, fixed number formatting).
#include "coadapt/adapt/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"

namespace coadapt {

namespace {

std::string f(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// A log–log or lin panel mapping data to pixels.
struct Panel {
  double x0, y0, w, h;        // pixel box
  double lx0, lx1, ly0, ly1;  // data range (log10 when logarithmic)
  bool log_x, log_y;
  double px(double x) const {
    const double v = log_x ? std::log10(x) : x;
    return x0 + (v - lx0) / (lx1 - lx0) * w;
  }
  double py(double y) const {
    const double v = log_y ? std::log10(y) : y;
    return y0 + h - (v - ly0) / (ly1 - ly0) * h;
  }
};

void axes(std::ostringstream& o, const Panel& p, const std::string& xlabel,
          const std::string& ylabel, const std::string& title) {
  o << "<rect x='" << f(p.x0) << "' y='" << f(p.y0) << "' width='" << f(p.w) << "' height='"
    << f(p.h) << "' fill='none' stroke='#333'/>\n";
  // Ticks: decades on log axes, about 5 steps on linear ones.
  auto ticks = [](double lo, double hi, bool log) {
    std::vector<double> t;
    if (log) {
      for (double e = std::ceil(lo); e <= std::floor(hi) + 1e-9; e += 1) t.push_back(e);
    } else {
      const double step = std::max(1.0, std::ceil((hi - lo) / 5.0));
      for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9; v += step) t.push_back(v + 0.0);
    }
    return t;
  };
  for (const double e : ticks(p.lx0, p.lx1, p.log_x)) {
    const double x = p.x0 + (e - p.lx0) / (p.lx1 - p.lx0) * p.w;
    o << "<line x1='" << f(x) << "' y1='" << f(p.y0 + p.h) << "' x2='" << f(x) << "' y2='"
      << f(p.y0) << "' stroke='#ddd'/>\n<text x='" << f(x) << "' y='" << f(p.y0 + p.h + 16)
      << "' font-size='11' text-anchor='middle'>" << (p.log_x ? "1e" + f(e) : f(e)) << "</text>\n";
  }
  for (const double e : ticks(p.ly0, p.ly1, p.log_y)) {
    const double y = p.y0 + p.h - (e - p.ly0) / (p.ly1 - p.ly0) * p.h;
    o << "<line x1='" << f(p.x0) << "' y1='" << f(y) << "' x2='" << f(p.x0 + p.w) << "' y2='"
      << f(y) << "' stroke='#ddd'/>\n<text x='" << f(p.x0 - 6) << "' y='" << f(y + 4)
      << "' font-size='11' text-anchor='end'>" << (p.log_y ? "1e" + f(e) : f(e)) << "</text>\n";
  }
  o << "<text x='" << f(p.x0 + p.w / 2) << "' y='" << f(p.y0 + p.h + 34)
    << "' font-size='12' text-anchor='middle'>" << xlabel << "</text>\n";
  o << "<text x='" << f(p.x0 - 48) << "' y='" << f(p.y0 + p.h / 2) << "' font-size='12' "
    << "text-anchor='middle' transform='rotate(-90 " << f(p.x0 - 48) << " " << f(p.y0 + p.h / 2)
    << ")'>" << ylabel << "</text>\n";
  o << "<text x='" << f(p.x0 + p.w / 2) << "' y='" << f(p.y0 - 8)
    << "' font-size='13' text-anchor='middle' font-weight='bold'>" << title << "</text>\n";
}

void polyline(std::ostringstream& o, const Panel& p, const std::vector<double>& x,
              const std::vector<double>& y, const char* colour, const char* label, int slot,
              bool dashed = false) {
  std::ostringstream pts;
  for (std::size_t i = 0; i < x.size(); ++i) pts << f(p.px(x[i])) << ',' << f(p.py(y[i])) << ' ';
  o << "<polyline fill='none' stroke='" << colour << "' stroke-width='2'"
    << (dashed ? " stroke-dasharray='6,4'" : "") << " points='" << pts.str() << "'/>\n";
  if (!dashed)
    for (std::size_t i = 0; i < x.size(); ++i)
      o << "<circle cx='" << f(p.px(x[i])) << "' cy='" << f(p.py(y[i])) << "' r='3' fill='"
        << colour << "'/>\n";
  const double ly = p.y0 + 16 + 16 * slot;
  o << "<line x1='" << f(p.x0 + p.w - 150) << "' y1='" << f(ly - 4) << "' x2='"
    << f(p.x0 + p.w - 125) << "' y2='" << f(ly - 4) << "' stroke='" << colour
    << "' stroke-width='2'" << (dashed ? " stroke-dasharray='6,4'" : "") << "/>\n<text x='"
    << f(p.x0 + p.w - 120) << "' y='" << f(ly) << "' font-size='11'>" << label << "</text>\n";
}

}  // namespace

std::string convergence_svg(const StudyReport& r, int degree) {
  std::vector<double> n, l2, h1, its_x, its;
  for (const auto& c : r.cycles) {
    if (c.error_L2 && c.error_H1 && *c.error_L2 > 0 && *c.error_H1 > 0) {
      n.push_back(c.n_dofs);
      l2.push_back(*c.error_L2);
      h1.push_back(*c.error_H1);
    }
    its_x.push_back(c.cycle);
    its.push_back(c.solver.iterations);
  }
  std::ostringstream o;
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='960' height='420' "
       "font-family='sans-serif'>\n<rect width='960' height='420' fill='white'/>\n";
  if (n.size() >= 1) {
    double ymin =
        std::min(*std::min_element(l2.begin(), l2.end()), *std::min_element(h1.begin(), h1.end()));
    double ymax =
        std::max(*std::max_element(l2.begin(), l2.end()), *std::max_element(h1.begin(), h1.end()));
    const double xmin = *std::min_element(n.begin(), n.end()),
                 xmax = *std::max_element(n.begin(), n.end());
    Panel p{80,
            40,
            420,
            320,
            std::floor(std::log10(xmin)),
            std::ceil(std::log10(xmax * 1.01)),
            std::floor(std::log10(ymin)),
            std::ceil(std::log10(ymax * 1.01)),
            true,
            true};
    if (p.lx1 <= p.lx0) p.lx1 = p.lx0 + 1;
    if (p.ly1 <= p.ly0) p.ly1 = p.ly0 + 1;
    axes(o, p, "degrees of freedom", "error", "error vs n_dofs");
    polyline(o, p, n, l2, "#1f77b4", "L2 error", 0);
    polyline(o, p, n, h1, "#d62728", "H1 seminorm error", 1);
    // Reference slopes through the first point: L2 −(p+1)/d, H1 −p/d.
    const double dim = r.dimension;
    const double sl2 = -(degree + 1) / dim, sh1 = -degree / dim;
    std::vector<double> rx{n.front(), n.back()};
    polyline(o, p, rx, {l2.front(), l2.front() * std::pow(n.back() / n.front(), sl2)}, "#1f77b4",
             ("slope " + f(sl2)).c_str(), 2, true);
    polyline(o, p, rx, {h1.front(), h1.front() * std::pow(n.back() / n.front(), sh1)}, "#d62728",
             ("slope " + f(sh1)).c_str(), 3, true);
  } else {
    o << "<text x='290' y='200' font-size='13' text-anchor='middle'>no exact solution: no error "
         "curve</text>\n";
  }
  if (!its.empty()) {
    const double imax = std::max(1.0, *std::max_element(its.begin(), its.end()));
    Panel q{600, 40, 320, 320, -0.5, its_x.back() + 0.5, 0, imax * 1.15, false, false};
    axes(o, q, "cycle", "iterations", "linear solver iterations");
    polyline(o, q, its_x, its, "#2ca02c",
             r.cycles.front().solver.type == SolverType::AmgPcg
                 ? "AMG-PCG"
                 : to_string(r.cycles.front().solver.type).c_str(),
             0);
  }
  o << "</svg>\n";
  return o.str();
}

std::string work_precision_svg(const StudyReport& co, const StudyReport& eo) {
  const bool exact = !co.cycles.empty() && co.cycles.front().error_H1.has_value();
  // The error in the norm the problem adapts for (Adaptation/norm): L2 when
  // it says so, H1 otherwise (Linf is measured by neither: H1).
  bool l2 = false;
  for (const auto& [key, value] : co.parameters)
    if (key == "Adaptation/norm") l2 = value == "L2";
  l2 = l2 && exact && co.cycles.front().error_L2.has_value();
  struct Curve {
    std::vector<double> work, error, dofs, solve;
  };
  auto curve = [&](const StudyReport& r) {
    Curve c;
    double w = 0, s = 0;
    for (const auto& cy : r.cycles) {
      w += cy.times.total_s;
      s += cy.times.solve_s;
      const std::optional<double> e = l2 ? cy.error_L2 : (exact ? cy.error_H1 : cy.estimate);
      if (!e || !(*e > 0) || !(w > 0)) continue;
      c.work.push_back(w);
      c.error.push_back(*e);
      c.dofs.push_back(cy.n_dofs);
      c.solve.push_back(std::max(s, 1e-6));
    }
    return c;
  };
  const Curve a = curve(co), b = curve(eo);
  std::ostringstream o;
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='960' height='420' "
       "font-family='sans-serif'>\n<rect width='960' height='420' fill='white'/>\n";
  auto range = [](const std::vector<double>& x, const std::vector<double>& y, double& lo,
                  double& hi) {
    for (double v : x) lo = std::min(lo, v), hi = std::max(hi, v);
    for (double v : y) lo = std::min(lo, v), hi = std::max(hi, v);
  };
  if (!a.work.empty() && !b.work.empty()) {
    double x0 = INFINITY, x1 = 0, y0 = INFINITY, y1 = 0;
    range(a.work, b.work, x0, x1);
    range(a.error, b.error, y0, y1);
    Panel p{80,
            40,
            420,
            320,
            std::floor(std::log10(x0)),
            std::ceil(std::log10(x1 * 1.01)),
            std::floor(std::log10(y0)),
            std::ceil(std::log10(y1 * 1.01)),
            true,
            true};
    axes(o, p, "cumulative total seconds (mesh + assemble + solve + estimate)",
         l2 ? "L2 error" : (exact ? "H1 seminorm error" : "error estimate"), "work-precision");
    polyline(o, p, a.work, a.error, "#d62728", "co-adapted", 0);
    polyline(o, p, b.work, b.error, "#1f77b4", "error-only", 1);
    double d0 = INFINITY, d1 = 0, s0 = INFINITY, s1 = 0;
    range(a.dofs, b.dofs, d0, d1);
    range(a.solve, b.solve, s0, s1);
    Panel q{600,
            40,
            320,
            320,
            std::floor(std::log10(d0)),
            std::ceil(std::log10(d1 * 1.01)),
            std::floor(std::log10(s0)),
            std::ceil(std::log10(s1 * 1.01)),
            true,
            true};
    axes(o, q, "degrees of freedom", "cumulative solve seconds", "solver cost");
    polyline(o, q, a.dofs, a.solve, "#d62728", "co-adapted", 0);
    polyline(o, q, b.dofs, b.solve, "#1f77b4", "error-only", 1);
  } else {
    o << "<text x='480' y='200' font-size='13' text-anchor='middle'>no error data</text>\n";
  }
  o << "</svg>\n";
  return o.str();
}

bool write_plot(const std::string& svg, const std::string& path) {
  write_file_atomically(path, [&](std::ostream& o) { o << svg; });
  static const bool have_rsvg = std::system("command -v rsvg-convert > /dev/null 2>&1") == 0;
  if (!have_rsvg) return false;
  std::filesystem::path png(path);
  png.replace_extension(".png");
  const auto quote = [](const std::string& s) {
    std::string q = "'";
    for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  try {
    write_path_atomically(png.string(), [&](const std::string& tmp) {
      const std::string cmd = "rsvg-convert --format=png --zoom=1.5 --background-color=white -o " +
                              quote(tmp) + " " + quote(path) + " > /dev/null 2>&1";
      COADAPT_CHECK(std::system(cmd.c_str()) == 0, png.string(), ": rsvg-convert failed");
    });
  } catch (const InputError&) {
    return false;  // the PNG is a convenience; the SVG is written
  }
  return true;
}

}  // namespace coadapt
