#pragma once
// File I/O that never leaves a half-written output: everything is written to a temporary
// beside the destination and renamed over it only once complete.

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rayfold {

std::vector<std::byte> read_file(const std::filesystem::path& path);
std::string read_text_file(const std::filesystem::path& path);

void write_file_atomic(const std::filesystem::path& path, std::span<const std::byte> bytes);
void write_text_file_atomic(const std::filesystem::path& path, std::string_view text);

// For writers that need a path of their own (OpenEXR, stb): write to temp_path(), then
// commit(). If commit() is never reached (an exception), the temporary is removed.
class AtomicOutput {
 public:
  explicit AtomicOutput(std::filesystem::path destination);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::filesystem::path& temp_path() const { return temp_; }
  void commit();

 private:
  std::filesystem::path destination_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// The directory holding the running executable (from /proc/self/exe).
std::filesystem::path executable_directory();

}  // namespace rayfold
