#pragma once
// What the command-line tests share: the `pec` binary under test, a tiny scene to run, a
// fresh temporary directory and a shell call's exit status.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

// The binary under test: $PEC_BINARY (the device bundle's), else the build's.
inline std::string pec_binary() {
  const char* env = std::getenv("PEC_BINARY");
  return env ? env : PEC_BINARY;
}

// A small tank (a few hundred particles) ending at `end` seconds, written into dir; returns
// the start of a `pec run` command line for it.
inline std::string tiny_run(const std::filesystem::path& dir, double end, double max_speed = 100.0,
                            const std::string& file = "tiny.json") {
  const nlohmann::json scene = {
      {"name", "tiny"},
      {"spacing", 0.02},
      {"max_speed", max_speed},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.25, 0.3, 0.15}}}},
      {"time", {{"end", end}, {"frame_dt", 0.02}}},
      {"fluids",
       {{{"name", "water"},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.1, 0.16, 0.1}}}}}}},
      {"boundaries",
       {{{"name", "tank"},
         {"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.2, 0.2, 0.1}}}}}}}};
  std::ofstream(dir / file) << scene.dump();
  return pec_binary() + " run '" + (dir / file).string() + "' --quiet ";
}

// An empty directory of that name under the system's temporary directory.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline int sh(const std::string& cmd) {
  const int st = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// The same, with stderr kept in the file `err`.
inline int sh_stderr(const std::string& cmd, const std::filesystem::path& err) {
  const int st = std::system((cmd + " > /dev/null 2> '" + err.string() + "'").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// A command's exit code and its stderr (through the file `err`).
struct ShellResult {
  int code;
  std::string err;
};
inline ShellResult sh_result(const std::string& cmd, const std::filesystem::path& err) {
  ShellResult r{sh_stderr(cmd, err), {}};
  std::ifstream in(err);
  r.err.assign(std::istreambuf_iterator<char>(in), {});
  return r;
}
