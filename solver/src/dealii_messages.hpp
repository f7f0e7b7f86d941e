#pragma once
// Turns deal.II's multi-line exception text into one line for coadapt's
// messages. Private to coadapt::solver.

#include <deal.II/base/exceptions.h>

#include <iostream>
#include <regex>
#include <sstream>
#include <string>

namespace coadapt {

/// The "Additional information" part of a deal.II exception, on one line.
inline std::string dealii_message(const dealii::ExceptionBase& e) {
  std::string text = e.what();
  const std::string marker = "Additional information:";
  const auto pos = text.find(marker);
  if (pos != std::string::npos) text = text.substr(pos + marker.size());
  // Drop the stack trace and the separator lines.
  const auto stack = text.find("Stacktrace:");
  if (stack != std::string::npos) text.erase(stack);
  std::string out;
  bool space = false;
  for (const char c : text) {
    if (c == '\n' || c == '\t' || c == ' ' || c == '\r') {
      space = !out.empty();
      continue;
    }
    if (c == '-' && !out.empty() && out.back() == '-') continue;
    if (space) out += ' ';
    space = false;
    out += c;
  }
  while (!out.empty() && (out.back() == '-' || out.back() == ' ')) out.pop_back();
  // ParameterHandler's "Line <12> of file <a.prm>: " becomes the usual "a.prm:12: ".
  static const std::regex location("Line <([0-9]+)> of file <([^>]*)>: ");
  return std::regex_replace(out, location, "$2:$1: ");
}

}  // namespace coadapt

namespace coadapt {

/// Silences std::cerr for its lifetime (deal.II's muParser wrapper prints
/// parse errors there before throwing; coadapt reports them in one line).
class SilenceCerr {
 public:
  SilenceCerr() : old_(std::cerr.rdbuf(sink_.rdbuf())) {}
  ~SilenceCerr() { std::cerr.rdbuf(old_); }
  SilenceCerr(const SilenceCerr&) = delete;
  SilenceCerr& operator=(const SilenceCerr&) = delete;

 private:
  std::ostringstream sink_;
  std::streambuf* old_;
};

}  // namespace coadapt
