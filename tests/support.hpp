// Helpers shared by the test suites: temporary directories, whole-file reads, and running the demcal CLI.
#pragma once
#include <array>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace test_support {

// An empty directory <tmp>/demcal_test_<name>_<pid>.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / fmt::format("demcal_test_{}_{}", name, ::getpid());
  std::filesystem::remove_all(d);
  return d;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// How often `what` occurs in `text` (overlapping occurrences counted).
inline std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

struct CliResult {
  int code;
  std::string output;  // standard output and error together
};

// Runs a shell command; code is the exit status (−1 if it did not exit normally, e.g. a crash).
inline CliResult run_command(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// Runs `demcal <args>`.
inline CliResult run_cli(const std::string& args) { return run_command(std::string(DEMCAL_CLI) + " " + args); }

}  // namespace test_support
