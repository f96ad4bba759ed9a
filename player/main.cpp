// rayfold-play: plays compiled content, in a window or headless. Thin by design: parse the
// command line, open the content (which refuses a damaged pack before any window opens), and
// hand over to the front end.

#include <memory>

#include <fmt/format.h>

#include "engine/core/command_line.h"
#include "engine/core/error.h"
#include "engine/core/program.h"
#include "engine/gpu/context.h"
#include "player/headless.h"
#include "player/window.h"

namespace {

using namespace rayfold;

// `devices`: what Vulkan sees here, and which device --device would pick.
int list_devices(const gpu::ContextOptions& options) {
  const gpu::Context context(options);
  for (const auto& d : context.available_devices()) {
    const bool chosen = d.name == context.info().name;
    fmt::print("{} {} ({}), Vulkan {}.{}, {}anisotropic filtering, storage binding {} MiB\n", chosen ? "*" : " ",
               d.name, vk::to_string(d.type), VK_API_VERSION_MAJOR(d.api_version), VK_API_VERSION_MINOR(d.api_version),
               d.anisotropy ? "" : "no ", d.max_storage_range >> 20);
  }
  return 0;
}

player::ParameterPoint parse_start(const std::string& text) {
  const std::optional<player::ParameterPoint> point = player::parse_point(text);
  if (!point || point->empty()) throw usage_error("--start {}: expected sample indices such as 3,1.5", text);
  return *point;
}

}  // namespace

int main(int argc, char** argv) {
  return run_program("rayfold-play", [&] {
    CLI::App app{"Plays content compiled by rayfold-compile, in a window or headless.", "rayfold-play"};
    cli::CommonOptions common;
    cli::add_common_options(app, common);
    app.require_subcommand(0, 1);
    auto* devices = app.add_subcommand("devices", "List Vulkan devices; * marks the one --device selects");

    std::string pack, size, start;
    bool headless = false, exr = false, predecoded = false;
    player::PlayerSettings settings;
    player::HeadlessOptions replay;
    player::WindowOptions window;
    size_t cache_mib = settings.cache.memory_bound >> 20;
    app.add_option("pack", pack, "Compiled content (.rfpack)");
    app.add_flag("--headless", headless, "Render without a display: frames and timing.json into --out");
    app.add_option("--trajectory", replay.trajectory,
                   "diagonal, or a file of points (one sample index per dimension per line)");
    app.add_option("--frames", replay.frames,
                   "Frames to play (headless: 0 = one per sample of the longest dimension; window: 0 = until closed)");
    app.add_option("--out", replay.out, "Headless: the directory for frame-NNNN.png and timing.json");
    app.add_flag("--exr", exr, "Headless: also write linear frame-NNNN.exr");
    app.add_flag("--predecoded", predecoded,
                 "Headless: decode every texture first and time drawing only (benchmark baseline)");
    app.add_option("--size", size, "Display size WIDTHxHEIGHT (default: the content's frame size)");
    app.add_option("--supersampling", settings.supersampling,
                   "Raster samples per display pixel and axis (default: the space's, which the reference raster uses)")
        ->check(CLI::Range(1, 4));
    app.add_flag("--blend", settings.blend, "Blend the samples around the point instead of showing the nearest");
    app.add_option("--start", start, "Window: the first point, sample indices per dimension (e.g. 2,0.5)");
    app.add_option("--capture", window.capture, "Window: write the last presented frame to this PNG");
    app.add_option("--lifetime", settings.cache.lifetime_frames,
                   "Cache: frames a leaf-level image lives after its last use (L)")
        ->check(CLI::PositiveNumber);
    app.add_option("--lifetime-growth", settings.cache.lifetime_growth, "Cache: lifetime factor per pyramid level (F)")
        ->check(CLI::Range(1.0, 1e6));
    app.add_option("--cache-mib", cache_mib, "Cache: memory bound of decoded level images, MiB");
    app.add_option("--threads", settings.decode_threads, "Entropy-decoding threads (0: one per core)");

    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    cli::apply_log_options(common);
    gpu::ContextOptions device;
    device.device = gpu::parse_device_preference(common.device);
    device.validation = common.validation;
    device.validation_log = std::make_shared<gpu::ValidationLog>();
    if (*devices) {
      const int code = list_devices(device);
      device.validation_log->require_empty();
      return code;
    }
    if (pack.empty()) throw usage_error("no content: give a .rfpack (or the devices subcommand)");
    if (headless && replay.out.empty()) throw usage_error("--headless needs --out DIR");
    settings.cache.memory_bound = cache_mib << 20;
    if (!size.empty()) std::tie(settings.width, settings.height) = cli::parse_size(size);
    // Opening checks the whole pack, so a damaged one fails here, before any window exists.
    const player::PlaybackContent content = player::PlaybackContent::open(pack);
    if (headless) {
      replay.exr = exr;
      replay.predecoded = predecoded;
      return player::play_headless(content, device, settings, replay);
    }
    window.frames = replay.frames;
    window.width = settings.width;
    window.height = settings.height;
    if (!start.empty()) window.start = parse_start(start);
    return player::play_in_window(content, device, settings, window);
  });
}
