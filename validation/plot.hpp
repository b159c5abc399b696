#pragma once
// PNG plots of validation results, drawn by Debian's gnuplot (installed by scripts/setup).
// Each plot is a gnuplot script with its data inlined, written beside the PNG so that a
// user can re-draw or restyle it without re-running the case.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "validation/report.hpp"

namespace pec::validation {

// Whether `gnuplot` is on the PATH.
bool have_gnuplot();

// One curve: a title, a gnuplot style ("lines", "points", "linespoints") and its (x, y).
struct Curve {
  std::string title;
  std::string style = "linespoints";
  std::vector<std::pair<double, double>> xy;
};

struct Figure {
  Figure(std::string t, std::string x, std::string y)
      : title(std::move(t)), xlabel(std::move(x)), ylabel(std::move(y)) {}
  std::string title, xlabel, ylabel;
  bool logx = false, logy = false;
  std::vector<Curve> curves;
};

// Writes PATH.gp (the script, data inlined) and, when gnuplot is there, PATH (a PNG).
// Returns "" on success, else why no PNG was drawn (the script is still written).
std::string draw(const Figure& fig, const std::filesystem::path& png);

// The figures a case's details hold (front against the analytic law, pressure profile,
// energy history...); none for a case without curves.
std::vector<std::pair<std::string, Figure>> case_figures(const CaseResult& r);

// Draws every figure of every result into DIR/NAME_FIGURE.png; returns the lines of what
// could not be drawn (empty: all drawn).
std::vector<std::string> draw_case_figures(const std::vector<CaseResult>& results,
                                           const std::filesystem::path& dir);

}  // namespace pec::validation
