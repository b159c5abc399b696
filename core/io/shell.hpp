#pragma once
// Starting the helper programs a run may use (gnuplot for plots, ffmpeg for movies).

#include <cstdlib>
#include <string>

namespace pec {

// A POSIX shell word: single quotes, each ' written as '\''.
inline std::string shell_quoted(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Whether `program` is on the PATH.
inline bool have_program(const std::string& program) {
  return std::system(("command -v " + shell_quoted(program) + " > /dev/null 2>&1").c_str()) == 0;
}

}  // namespace pec
