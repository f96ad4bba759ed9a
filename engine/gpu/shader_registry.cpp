#include "engine/gpu/shader_registry.h"

#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>

#include "engine/core/error.h"
#include "engine/core/file_io.h"

namespace rayfold::gpu {
namespace fs = std::filesystem;

fs::path shader_directory() {
  if (const char* env = std::getenv("RAYFOLD_SHADER_DIR"); env && *env) return env;
  return executable_directory().parent_path() / "share" / "rayfold" / "shaders";
}

const std::vector<uint32_t>& load_spirv(const std::string& name) {
  static std::mutex mutex;
  static std::map<std::string, std::vector<uint32_t>> cache;
  std::lock_guard lock(mutex);
  if (auto it = cache.find(name); it != cache.end()) return it->second;

  const fs::path path = shader_directory() / (name + ".spv");
  if (!fs::exists(path))
    throw internal_error("shader '{}' not found in {} (is the build complete? RAYFOLD_SHADER_DIR overrides)", name,
                         shader_directory().string());
  const auto bytes = read_file(path);
  if (bytes.size() % 4 != 0 || bytes.size() < 20) throw internal_error("'{}' is not SPIR-V", path.string());
  std::vector<uint32_t> words(bytes.size() / 4);
  std::memcpy(words.data(), bytes.data(), bytes.size());
  if (words[0] != 0x07230203u) throw internal_error("'{}' is not SPIR-V (bad magic)", path.string());
  return cache.emplace(name, std::move(words)).first->second;
}

vk::raii::ShaderModule make_shader_module(const vk::raii::Device& device, const std::string& name) {
  const auto& words = load_spirv(name);
  return vk::raii::ShaderModule(device,
                                vk::ShaderModuleCreateInfo{.codeSize = words.size() * 4, .pCode = words.data()});
}

}  // namespace rayfold::gpu
