#pragma once
// Turns deal.II's multi-line exception text into one line for coadapt's
// messages. Private to coadapt::solver.

#include <deal.II/base/exceptions.h>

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
  return out;
}

}  // namespace coadapt
