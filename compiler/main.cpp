// rayfold-compile: turns a scene and a parameter space into content for rayfold-play.
// Thin by design: parse the command line, call a stage (compiler/*_stage.cpp).

#include <memory>

#include "compiler/stages.h"
#include "engine/core/command_line.h"
#include "engine/core/program.h"

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-compile", [&] {
    CLI::App app{"Compiles ray-traced parameterized image spaces into textures a rasterizer replays.", "rayfold-compile"};
    cli::CommonOptions common;
    cli::add_common_options(app, common);
    app.require_subcommand(1);

    std::filesystem::path space_file;
    auto* space = app.add_subcommand("space", "Check a space.json against its scene and print a summary");
    space->add_option("SPACE", space_file, "space.json")->required();

    compiler::PreviewOptions preview_options;
    auto* preview = app.add_subcommand("preview", "Rasterize the scene at parameter samples to PNG (a quick look)");
    preview->add_option("SPACE", preview_options.space_file, "space.json")->required();
    preview->add_option("--out", preview_options.out_dir, "Output directory")->required();
    preview->add_option("--samples", preview_options.samples, "Samples to draw, e.g. 0-3,9")->capture_default_str();
    preview->add_option("--width", preview_options.width, "Image width (default: the space's)");
    preview->add_option("--height", preview_options.height, "Image height (default: the space's)");

    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    cli::apply_log_options(common);
    const compiler::GlobalOptions global{
        .device = {.device = gpu::parse_device_preference(common.device),
                   .validation = common.validation,
                   .validation_log = std::make_shared<gpu::ValidationLog>()}};

    int code = 0;
    if (*space) code = compiler::run_space(space_file);
    if (*preview) code = compiler::run_preview(global, preview_options);
    global.device.validation_log->require_empty();
    return code;
  });
}
