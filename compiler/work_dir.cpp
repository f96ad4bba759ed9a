#include "compiler/work_dir.h"

#include <string>

#include <fmt/format.h>

#include "engine/core/error.h"
#include "engine/core/file_io.h"

namespace rayfold::compiler {
namespace fs = std::filesystem;

SamplePaths sample_paths(const fs::path& work_dir, size_t sample) {
  const fs::path dir = work_dir / "samples" / std::to_string(sample);
  return {dir, dir / "gold.exr", dir / "gold.key"};
}

fs::path block_dir(const fs::path& work_dir, int stagger, size_t block) {
  return work_dir / "blocks" / std::to_string(stagger) / std::to_string(block);
}

std::string read_key_file(const fs::path& key_file) {
  std::string text = read_text_file(key_file);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  return text;
}

std::vector<size_t> samples_with_gold(const ParameterSpace& space, const std::string& list, const fs::path& work_dir) {
  const std::vector<size_t> samples =
      list.empty() ? parse_sample_list(fmt::format("0-{}", space.sample_count() - 1), space.sample_count())
                   : parse_sample_list(list, space.sample_count());
  for (size_t s : samples) {
    const SamplePaths paths = sample_paths(work_dir, s);
    if (!fs::exists(paths.gold) || !fs::exists(paths.gold_key))
      throw bad_input("sample {} has no gold layers in {}: run `rayfold-compile render` or `import` first", s,
                      paths.dir.string());
  }
  return samples;
}

bool is_up_to_date(const fs::path& product, const fs::path& key_file, const Hash128& key) {
  return fs::exists(product) && fs::exists(key_file) && read_key_file(key_file) == key.hex();
}

}  // namespace rayfold::compiler
