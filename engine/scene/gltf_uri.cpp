#include "engine/scene/gltf_uri.h"

#include <tiny_gltf.h>  // declarations only: paths expand and files are found as tinygltf does it

namespace rayfold {
namespace {

// tinygltf's dlib::urldecode and JoinPath, which are internal to its translation unit.
std::string urldecode(const std::string& s) {
  auto hex = [](unsigned char c) -> unsigned char {
    if (c >= '0' && c <= '9') return static_cast<unsigned char>(c - '0');
    if (c >= 'a' && c <= 'f') return static_cast<unsigned char>(c - 'a' + 10);
    if (c >= 'A' && c <= 'F') return static_cast<unsigned char>(c - 'A' + 10);
    return 0;
  };
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+') {
      out += ' ';
    } else if (s[i] == '%' && s.size() > i + 2) {
      out += static_cast<char>((hex(static_cast<unsigned char>(s[i + 1])) << 4) |
                               hex(static_cast<unsigned char>(s[i + 2])));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string join_path(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  return dir.back() == '/' ? dir + name : dir + "/" + name;
}

}  // namespace

std::string find_external_file(const std::string& uri, const std::string& base_dir) {
  const std::string name = urldecode(uri);
  if (name.empty()) return {};
  for (const std::string& dir : {base_dir, std::string(".")}) {
    const std::string candidate = tinygltf::ExpandFilePath(join_path(dir, name), nullptr);
    if (tinygltf::FileExists(candidate, nullptr)) return candidate;
  }
  return {};
}

}  // namespace rayfold
