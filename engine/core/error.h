#pragma once
// The one error type of Rayfold: what failed, where (file, object, parameter sample), and what
// kind of failure it is, which decides the program's exit code (docs/cli.md).

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace rayfold {

enum class ErrorKind {
  Usage,     // the command line itself is wrong
  BadInput,  // a file or value given to us is malformed or out of range
  Device,    // no usable Vulkan device, or the device failed or lacks a limit we need
  Internal,  // a bug or an unexpected system failure
};

// Exit codes follow sysexits(3), so scripts can tell a bad file from a broken GPU.
int exit_code(ErrorKind kind);

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, std::string what);

  ErrorKind kind() const { return kind_; }
  const std::string& what_failed() const { return what_; }
  const std::optional<std::string>& file() const { return file_; }
  const std::optional<std::string>& object() const { return object_; }
  const std::optional<int64_t>& sample() const { return sample_; }

  // Context is added where it is known, often by a caller further up; each returns *this
  // so `throw e.in_file(path)` reads naturally. An inner context is never overwritten.
  Error& in_file(std::string_view path);
  Error& for_object(std::string_view name);
  Error& at_sample(int64_t index);

 private:
  void refresh_message();

  ErrorKind kind_;
  std::string what_;
  std::optional<std::string> file_;
  std::optional<std::string> object_;
  std::optional<int64_t> sample_;
};

// what() is the one-line message: "what (file 'x', object 'y', sample 3)".

template <typename... Args>
[[nodiscard]] Error bad_input(fmt::format_string<Args...> f, Args&&... args) {
  return Error(ErrorKind::BadInput, fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
[[nodiscard]] Error usage_error(fmt::format_string<Args...> f, Args&&... args) {
  return Error(ErrorKind::Usage, fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
[[nodiscard]] Error device_error(fmt::format_string<Args...> f, Args&&... args) {
  return Error(ErrorKind::Device, fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
[[nodiscard]] Error internal_error(fmt::format_string<Args...> f, Args&&... args) {
  return Error(ErrorKind::Internal, fmt::format(f, std::forward<Args>(args)...));
}

}  // namespace rayfold
