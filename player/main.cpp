// rayfold-play: plays compiled content. Thin by design: parse the command line, call the player.

#include <memory>

#include <fmt/format.h>

#include "engine/core/command_line.h"
#include "engine/core/program.h"
#include "engine/gpu/context.h"

namespace {

// `devices`: what Vulkan sees here, and which device --device would pick.
int list_devices(const rayfold::gpu::ContextOptions& options) {
  const rayfold::gpu::Context context(options);
  for (const auto& d : context.available_devices()) {
    const bool chosen = d.name == context.info().name;
    fmt::print("{} {} ({}), Vulkan {}.{}, {}anisotropic filtering, storage binding {} MiB\n", chosen ? "*" : " ", d.name,
               vk::to_string(d.type), VK_API_VERSION_MAJOR(d.api_version), VK_API_VERSION_MINOR(d.api_version),
               d.anisotropy ? "" : "no ", d.max_storage_range >> 20);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-play", [&] {
    CLI::App app{"Plays content compiled by rayfold-compile, in a window or headless.", "rayfold-play"};
    cli::CommonOptions common;
    cli::add_common_options(app, common);
    app.require_subcommand(1);
    auto* devices = app.add_subcommand("devices", "List Vulkan devices; * marks the one --device selects");

    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    cli::apply_log_options(common);
    const gpu::ContextOptions device{.device = gpu::parse_device_preference(common.device),
                                     .validation = common.validation,
                                     .validation_log = std::make_shared<gpu::ValidationLog>()};
    int code = 0;
    if (*devices) code = list_devices(device);
    device.validation_log->require_empty();
    return code;
  });
}
