// Running the project's command-line tools from a test: the built tool's path, and one run of
// it with its exit status and everything it printed.
#pragma once

#include <doctest/doctest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace dlivo_test {

struct ToolRun {
  int status = -1;     ///< exit status, -1 if the tool did not exit normally
  std::string output;  ///< stdout and stderr together
};

/// Runs `exe` with `args` (a shell fragment: quote paths) and waits for it.
inline ToolRun run_tool(const std::filesystem::path& exe, const std::string& args) {
  ToolRun r;
  const std::string cmd = "'" + exe.string() + "' " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// The tool `name` of this build, or an empty path (and a message) when it was not built: the
/// tool checks are then skipped.
inline std::filesystem::path built_tool(const char* name) {
  const std::filesystem::path p = std::filesystem::path(DLIVO_BIN_DIR) / name;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) {
    MESSAGE(name << " not built: skipping the tool checks");
    return {};
  }
  return p;
}

}  // namespace dlivo_test
