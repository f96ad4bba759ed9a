#include <string>

#include <fmt/format.h>

#include "compiler/stages.h"
#include "engine/scene/parameter_space.h"

namespace rayfold::compiler {

namespace {

// "viewpoint", or what the dimension moves; a camera moved together with anything else is
// worth splitting, since only a pure viewpoint dimension lets the diffuse layer be solved
// across it.
std::string motion_text(const Dimension& dim) {
  if (dim.viewpoint) return "viewpoint";
  if (dim.moves.empty()) return "moves no object, light or the camera";
  std::string text = fmt::format("moves {}", fmt::join(dim.moves, ", "));
  if (dim.moves.front().starts_with("camera "))
    text +=
        " (not a viewpoint dimension: it moves the camera and more; split it so the diffuse layer is solved across the "
        "camera's motion)";
  return text;
}

}  // namespace

int run_space(const std::filesystem::path& space_file) {
  ParameterSpace space = ParameterSpace::load(space_file);
  const Scene scene = space.load_scene();
  fmt::print("space {}\n", space_file.string());
  fmt::print("  scene {}: {} objects, {} triangles, {} lights, {} cameras, {} animations\n",
             space.scene_path().string(), scene.objects.size(), scene.triangle_count(), scene.lights.size(),
             scene.cameras.size(), scene.animations.size());
  fmt::print("  camera {}\n", scene.cameras.at(static_cast<size_t>(space.camera_index())).name);
  fmt::print("  image {}x{}, supersampling {}, {} samples per pixel\n", space.image().width, space.image().height,
             space.image().supersampling, space.samples_per_pixel());
  for (size_t d = 0; d < space.dimensions().size(); ++d) {
    const Dimension& dim = space.dimensions()[d];
    fmt::print("  dimension {} '{}': {} {} samples over [{}, {}]{}, block {}, {}\n", d, dim.name,
               dimension_kind_name(dim.kind), dim.samples, dim.start, dim.end, dim.wraps() ? " (wraps)" : "",
               space.block_size()[d], motion_text(dim));
  }
  fmt::print("  {} parameter samples in {} blocks\n", space.sample_count(), space.block_count());
  return 0;
}

}  // namespace rayfold::compiler
