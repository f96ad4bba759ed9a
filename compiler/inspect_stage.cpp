// `rayfold-compile inspect`: an .rfpack's contents and where its bytes go, per object, layer and
// pyramid level (the file is fully verified on open, so this is also a check).

#include <fmt/format.h>

#include "compiler/stages.h"
#include "engine/codec/rfpack.h"
#include "engine/scene/parameter_space.h"

namespace rayfold::compiler {

int run_inspect(const std::filesystem::path& file) {
  const codec::Rfpack pack = codec::Rfpack::open(file);
  fmt::print("{}\n{}", file.string(), codec::describe(pack));
  const codec::ContentInfo& info = pack.info();
  // Per object and layer: blocks, bytes per level from the top, dropped images.
  for (uint32_t o = 0; o < info.objects.size(); ++o)
    for (int l = 0; l < codec::kLayerCount; ++l) {
      std::vector<uint64_t> levels;
      size_t images = 0, empty = 0, blocks = 0;
      for (size_t i = 0; i < info.images.size(); ++i) {
        const codec::ImageEntry& e = info.images[i];
        if (info.blocks[e.block].object != o || int(e.layer) != l) continue;
        if (levels.size() <= e.level) levels.resize(e.level + 1, 0);
        levels[e.level] += pack.image_bytes(i);
        ++images;
        empty += pack.image_bytes(i) == 0;
      }
      for (const codec::ObjectBlock& b : info.blocks) blocks += b.object == o;
      if (!images) continue;
      fmt::print("  {} {}: {} blocks, {} images ({} dropped), bytes per level {}\n", info.objects[o],
                 codec::to_string(codec::Layer(l)), blocks, images, empty, fmt::join(levels, " "));
    }
  // Samples inside an object's blocks at which it was too little in view to be inferred.
  for (uint32_t o = 0; o < info.objects.size(); ++o) {
    std::vector<size_t> unseen;
    for (const codec::ObjectBlock& b : info.blocks) {
      if (b.object != o) continue;
      for (uint32_t leaf : b.unseen) {
        size_t linear = 0, rest = leaf;
        std::vector<size_t> index(b.count.size());
        for (size_t d = 0; d < b.count.size(); ++d) index[d] = b.first[d] + rest % b.count[d], rest /= b.count[d];
        for (size_t d = index.size(); d-- > 0;) linear = linear * info.samples[d] + index[d];
        unseen.push_back(linear);
      }
    }
    if (!unseen.empty())
      fmt::print("  {} is unseen (no texture coded) at {} samples inside its blocks: {}\n", info.objects[o],
                 unseen.size(), format_sample_list(unseen));
  }
  return 0;
}

}  // namespace rayfold::compiler
