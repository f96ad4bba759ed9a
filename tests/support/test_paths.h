#pragma once
// Where tests find their inputs and put their scratch files.

#include <filesystem>
#include <string>

namespace rayfold::test {

std::filesystem::path source_dir();  // the repository root
std::filesystem::path binary_dir();  // the build tree (bin/, share/rayfold/shaders/)
// ../shared beside the repository (samples/ and other shared inputs); RAYFOLD_SHARED_DIR overrides.
std::filesystem::path shared_dir();
// bin/<program> in the build tree.
std::filesystem::path program(const std::string& name);

// A fresh, empty directory for the running test, removed when the object dies.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Runs a shell command; returns its exit status and fills output with stdout+stderr.
int run_command(const std::string& command, std::string* output = nullptr);

}  // namespace rayfold::test
