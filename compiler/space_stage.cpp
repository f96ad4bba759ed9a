#include <fmt/format.h>

#include "compiler/stages.h"
#include "engine/scene/parameter_space.h"

namespace rayfold::compiler {

int run_space(const std::filesystem::path& space_file) {
  ParameterSpace space = ParameterSpace::load(space_file);
  const Scene scene = space.load_scene();
  fmt::print("space {}\n", space_file.string());
  fmt::print("  scene {}: {} objects, {} triangles, {} lights, {} cameras, {} animations\n", space.scene_path().string(),
             scene.objects.size(), scene.triangle_count(), scene.lights.size(), scene.cameras.size(), scene.animations.size());
  fmt::print("  camera {}\n", scene.cameras.at(static_cast<size_t>(space.camera_index())).name);
  fmt::print("  image {}x{}, supersampling {}, {} samples per pixel\n", space.image().width, space.image().height,
             space.image().supersampling, space.samples_per_pixel());
  for (size_t d = 0; d < space.dimensions().size(); ++d) {
    const Dimension& dim = space.dimensions()[d];
    fmt::print("  dimension {} '{}': {} {} samples over [{}, {}]{}, block {}\n", d, dim.name, dimension_kind_name(dim.kind),
               dim.samples, dim.start, dim.end, dim.wraps() ? " (wraps)" : "", space.block_size()[d]);
  }
  fmt::print("  {} parameter samples in {} blocks\n", space.sample_count(), space.block_count());
  return 0;
}

}  // namespace rayfold::compiler
