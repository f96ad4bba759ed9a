#pragma once
// What the benchmarks that drive the programs share: quoting a path for the shell and running a
// command that must succeed, with its peak memory.

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "engine/core/error.h"
#include "engine/core/log.h"

namespace rayfold::shell {

inline std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// Runs `command` through the shell, logged; a non-zero exit is an error. Returns the peak resident
// memory in bytes of the command's processes (wait4's ru_maxrss: the largest of the shell and the
// descendants it waited for).
inline uint64_t run(const std::string& command) {
  log::info("bench: {}", command);
  const pid_t pid = fork();
  if (pid < 0) throw internal_error("cannot fork to run `{}`", command);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  if (wait4(pid, &status, 0, &usage) != pid) throw internal_error("lost `{}`", command);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw internal_error("`{}` failed ({})", command, status);
  return uint64_t(usage.ru_maxrss) * 1024;  // Linux gives kilobytes
}

}  // namespace rayfold::shell
