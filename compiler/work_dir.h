#pragma once
// The work directory's layout (docs/report-format.md): one folder per parameter sample, each
// product beside a key file holding the hash of the inputs and settings that made it.

#include <filesystem>
#include <string>
#include <vector>

#include "engine/core/hash.h"
#include "engine/scene/parameter_space.h"

namespace rayfold::compiler {

struct SamplePaths {
  std::filesystem::path dir;       // DIR/samples/<i>
  std::filesystem::path gold;      // gold.exr
  std::filesystem::path gold_key;  // gold.key
};
SamplePaths sample_paths(const std::filesystem::path& work_dir, size_t sample);

// DIR/blocks/<stagger>/<block>: the charts and diffuse groups of one block of one of the
// staggered block grids.
std::filesystem::path block_dir(const std::filesystem::path& work_dir, int stagger, size_t block);

// The key a key file holds (its text without the trailing newline).
std::string read_key_file(const std::filesystem::path& key_file);

// The samples `list` names (every sample of the space when it is empty), each checked to have its
// gold layers: a stage that reads them calls this before writing anything, so a bad list or a
// missing gold image leaves the work directory untouched.
std::vector<size_t> samples_with_gold(const ParameterSpace& space, const std::string& list,
                                      const std::filesystem::path& work_dir);

// True when `product` exists and `key_file` holds `key`: the work can be skipped.
bool is_up_to_date(const std::filesystem::path& product, const std::filesystem::path& key_file, const Hash128& key);

}  // namespace rayfold::compiler
