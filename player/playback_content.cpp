#include "player/playback_content.h"

#include "engine/core/error.h"

namespace rayfold::player {

PlaybackContent PlaybackContent::open(const std::filesystem::path& path) {
  codec::Rfpack pack = codec::Rfpack::open(path);
  try {
    const std::span<const uint8_t> glb = pack.scene_glb();
    Scene scene = load_gltf_bytes(std::as_bytes(glb), path.parent_path().string());
    ParameterSpace space = ParameterSpace::parse(pack.space_json(), path.parent_path(), path.string() + " (space)");
    space.bind(scene);
    const codec::ContentInfo& info = pack.info();
    if (info.objects.size() != scene.objects.size())
      throw bad_input("the content has {} objects, its scene {}", info.objects.size(), scene.objects.size());
    if (info.samples.size() != space.dimensions().size())
      throw bad_input("the content has {} parameter dimensions, its space {}", info.samples.size(),
                      space.dimensions().size());
    for (size_t d = 0; d < info.samples.size(); ++d)
      if (int(info.samples[d]) != space.dimensions()[d].samples)
        throw bad_input("dimension {} has {} samples in the content, {} in its space", d, info.samples[d],
                        space.dimensions()[d].samples);
    return PlaybackContent{std::move(pack), std::move(scene), std::move(space)};
  } catch (Error& e) {
    throw e.in_file(path.string());
  }
}

}  // namespace rayfold::player
