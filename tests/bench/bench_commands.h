#pragma once
// What the benchmarks that drive the programs share: quoting a path for the shell and running a
// command that must succeed.

#include <cstdlib>
#include <filesystem>
#include <string>

#include "engine/core/error.h"
#include "engine/core/log.h"

namespace rayfold::shell {

inline std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// Runs `command` through the shell, logged; a non-zero exit is an error.
inline void run(const std::string& command) {
  log::info("bench: {}", command);
  if (const int code = std::system(command.c_str()); code != 0) throw internal_error("`{}` failed ({})", command, code);
}

}  // namespace rayfold::shell
