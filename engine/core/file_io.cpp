#include "engine/core/file_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "engine/core/error.h"

namespace rayfold {
namespace fs = std::filesystem;

std::vector<std::byte> read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw bad_input("cannot open for reading: {}", std::strerror(errno)).in_file(path.string());
  const std::streamsize size = in.tellg();
  if (size < 0) throw bad_input("cannot determine file size").in_file(path.string());
  std::vector<std::byte> bytes(static_cast<size_t>(size));
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) throw bad_input("read failed").in_file(path.string());
  return bytes;
}

std::string read_text_file(const fs::path& path) {
  const auto bytes = read_file(path);
  return std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

AtomicOutput::AtomicOutput(fs::path destination) : destination_(std::move(destination)) {
  static std::atomic<unsigned> counter{0};
  const fs::path parent = destination_.parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw bad_input("cannot create directory: {}", ec.message()).in_file(parent.string());
  }
  temp_ = destination_;
  temp_ += ".tmp-" + std::to_string(getpid()) + "-" + std::to_string(counter++) + destination_.extension().string();
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicOutput::commit() {
  // fsync before rename so a crash cannot leave a complete-looking but empty file.
  const int fd = ::open(temp_.c_str(), O_RDONLY);
  if (fd < 0) throw internal_error("temporary output vanished before commit").in_file(temp_.string());
  ::fsync(fd);
  ::close(fd);
  std::error_code ec;
  fs::rename(temp_, destination_, ec);
  if (ec) throw internal_error("cannot move output into place: {}", ec.message()).in_file(destination_.string());
  committed_ = true;
}

void write_file_atomic(const fs::path& path, std::span<const std::byte> bytes) {
  AtomicOutput out(path);
  {
    std::ofstream file(out.temp_path(), std::ios::binary | std::ios::trunc);
    if (!file) throw internal_error("cannot open for writing: {}", std::strerror(errno)).in_file(path.string());
    file.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    file.flush();
    if (!file) throw internal_error("write failed: {}", std::strerror(errno)).in_file(path.string());
  }
  out.commit();
}

void write_text_file_atomic(const fs::path& path, std::string_view text) {
  write_file_atomic(path, std::as_bytes(std::span(text)));
}

fs::path executable_directory() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw internal_error("cannot locate the running executable: {}", ec.message());
  return exe.parent_path();
}

}  // namespace rayfold
