#include <chrono>

#include <nlohmann/json.hpp>

#include "compiler/stages.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/log.h"
#include "engine/core/timing.h"
#include "engine/gpu/scene_raster.h"
#include "engine/image/png.h"
#include "engine/scene/parameter_space.h"

namespace rayfold::compiler {

int run_preview(const GlobalOptions& global, const PreviewOptions& options) {
  ParameterSpace space = ParameterSpace::load(options.space_file);
  Scene scene = space.load_scene();
  const std::vector<size_t> samples = parse_sample_list(options.samples, space.sample_count());
  const int width = options.width.value_or(space.image().width);
  const int height = options.height.value_or(space.image().height);
  if (width < 1 || height < 1) throw usage_error("preview size must be positive, not {}x{}", width, height);

  gpu::Context context(global.device);
  if (static_cast<uint32_t>(std::max(width, height)) > context.info().max_image_dimension_2d)
    throw bad_input("preview size {}x{} exceeds the device's image limit {}", width, height,
                    context.info().max_image_dimension_2d);
  log::info("device: {}", context.info().name);
  gpu::SceneRaster raster(context, scene);

  nlohmann::json frames = nlohmann::json::array();
  double total_ms = 0;
  for (size_t sample : samples) {
    space.apply(scene, sample);
    const Camera& camera = scene.cameras.at(static_cast<size_t>(space.camera_index()));
    const auto start = Clock::now();
    const Image image =
        raster.render_preview(scene, camera, static_cast<uint32_t>(width), static_cast<uint32_t>(height));
    const double ms = milliseconds_since(start);
    total_ms += ms;
    const std::string name = fmt::format("preview_{:04}.png", sample);
    write_png(options.out_dir / name, image);
    frames.push_back({{"sample", sample}, {"file", name}, {"parameters", space.parameter_values(sample)}, {"ms", ms}});
    log::info("sample {} -> {} ({:.1f} ms)", sample, (options.out_dir / name).string(), ms);
  }

  const nlohmann::json report = {{"version", 1},
                                 {"space", options.space_file.string()},
                                 {"device", context.info().name},
                                 {"width", width},
                                 {"height", height},
                                 {"frames", frames},
                                 {"avg_ms", total_ms / static_cast<double>(samples.size())}};
  write_text_file_atomic(options.out_dir / "preview.json", report.dump(2) + "\n");
  return 0;
}

}  // namespace rayfold::compiler
