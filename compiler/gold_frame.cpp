#include "compiler/gold_frame.h"

#include "compiler/work_dir.h"
#include "engine/codec/content_raster.h"
#include "engine/core/error.h"
#include "engine/trace/gold_layers.h"

namespace rayfold::compiler {

std::vector<uint8_t> gold_display_frame(const std::filesystem::path& work_dir, size_t sample, float gamma) {
  const std::filesystem::path gold = sample_paths(work_dir, sample).gold;
  if (!std::filesystem::exists(gold))
    throw bad_input("sample {} has no gold render: run `rayfold-compile render` over it first", sample)
        .in_file(gold.string());
  return codec::display_bytes(read_gold_layers(gold).combined, gamma);
}

}  // namespace rayfold::compiler
