// rayfold-compile: turns a scene and a parameter space into content for rayfold-play.
// Thin by design: parse the command line, call a stage (compiler/*_stage.cpp).

#include <memory>

#include "compiler/stages.h"
#include "engine/core/command_line.h"
#include "engine/core/program.h"

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-compile", [&] {
    CLI::App app{"Compiles ray-traced parameterized image spaces into textures a rasterizer replays.",
                 "rayfold-compile"};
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

    compiler::RenderOptions render_options;
    auto* render =
        app.add_subcommand("render", "Ray trace gold-standard layers for every parameter sample (resumable)");
    render->add_option("SPACE", render_options.space_file, "space.json")->required();
    render->add_option("--work", render_options.work_dir, "Work directory")->required();
    render->add_option("--samples", render_options.samples, "Samples to render, e.g. 0-15,40 (default: all)");
    render->add_option("--spp", render_options.spp, "Samples per pixel (default: the space's)")
        ->check(CLI::PositiveNumber);
    render->add_option("--threads", render_options.threads, "Worker threads (default: all cores)");

    compiler::ImportOptions import_options;
    auto* import =
        app.add_subcommand("import", "Import layered EXRs rendered elsewhere (Blender Cycles, plain layout)");
    import->add_option("SPACE", import_options.space_file, "space.json")->required();
    import->add_option("--work", import_options.work_dir, "Work directory")->required();
    import->add_option("--from", import_options.from_dir, "Folder of per-sample EXRs")->required();
    import->add_option("--samples", import_options.samples, "Samples to import (default: all)");
    import->add_option("--pattern", import_options.pattern, "File name of sample i, fmt syntax")->capture_default_str();

    compiler::InferOptions infer_options;
    std::string infer_filter = "anisotropic";
    bool no_baselines = false;
    auto* infer =
        app.add_subcommand("infer", "Infer the textures a rasterizer reproduces the gold layers with (resumable)");
    infer->add_option("SPACE", infer_options.space_file, "space.json")->required();
    infer->add_option("--work", infer_options.work_dir, "Work directory (with gold layers from render or import)")
        ->required();
    infer->add_option("--samples", infer_options.samples, "Samples to infer (default: all)");
    infer->add_option("--filter", infer_filter, "Texture filter: bilinear, trilinear or anisotropic")
        ->capture_default_str();
    infer
        ->add_option("--coverage-threshold", infer_options.coverage_threshold,
                     "Gold coverage a constraining pixel needs")
        ->capture_default_str()
        ->check(CLI::Range(0.01f, 1.0f));
    infer
        ->add_option("--max-texels-per-pixel", infer_options.max_texels_per_pixel,
                     "Halve a chart's resolution while its used texels exceed this many per covered pixel")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    infer
        ->add_option("--tolerance", infer_options.tolerance,
                     "Solver tolerance (relative residual of the normal equations; a layer's is scaled by the square "
                     "root of its image over itself)")
        ->capture_default_str()
        ->check(CLI::Range(1e-7f, 0.5f));
    infer->add_flag("--no-baselines", no_baselines, "Skip the forward-mapping and ray-traced-texture comparisons");
    infer->add_option("--baseline-spp", infer_options.baseline_spp, "Paths per texel of the ray-traced baseline")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    infer->add_option("--threads", infer_options.threads,
                      "Worker threads of the ray-traced baseline (default: all cores)");

    compiler::EnvmapOptions envmap_options;
    auto* envmap = app.add_subcommand(
        "envmap", "Infer the environment maps of the reflectors' reflections from the gold layers (resumable)");
    envmap->add_option("SPACE", envmap_options.space_file, "space.json")->required();
    envmap->add_option("--work", envmap_options.work_dir, "Work directory (with gold layers from render or import)")
        ->required();
    envmap->add_option("--samples", envmap_options.samples, "Samples to infer (default: all)");
    envmap
        ->add_option("--face-size", envmap_options.face_size,
                     "Face size of the distant maps, a power of two (the local maps' is half; default: from the image)")
        ->check(CLI::Range(1u, 1024u));
    envmap->add_option("--tolerance", envmap_options.tolerance, "Solver tolerance")
        ->capture_default_str()
        ->check(CLI::Range(1e-7f, 0.5f));
    const auto add_pyramid_weight = [&](CLI::App* sub) {
      sub->add_option("--pyramid-weight", envmap_options.pyramid_weight,
                      "Weight of the maps' pyramidal term: how smooth their levels are held (and how much gold noise "
                      "they fit)")
          ->capture_default_str()
          ->check(CLI::Range(0.0f, 1e6f));
    };
    add_pyramid_weight(envmap);

    compiler::EncodeOptions encode_options;
    std::string encode_codec = "dct";
    bool uniform = false, no_evaluate = false;
    const auto add_encode_options = [&](CLI::App* sub) {
      sub->add_option("-o,--out", encode_options.out, "The .rfpack to write")->required();
      sub->add_option("--ratio", encode_options.ratio,
                      "Target compression ratio against the raw gold frames (w·h·3 bytes each)")
          ->check(CLI::PositiveNumber);
      sub->add_option("--bytes", encode_options.bytes, "Target size in bytes instead of a ratio")
          ->check(CLI::PositiveNumber);
      sub->add_option("--codec", encode_codec, "Level-image codec: dct or wavelet")->capture_default_str();
      sub->add_option("--alpha", encode_options.alpha, "No object's MSE above alpha times the mean (0: no cap)")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 100.0));
      sub->add_flag("--uniform", uniform, "Halve every dimension at every pyramid level (no adaptive schedules)");
      sub->add_flag("!--no-envmaps", encode_options.envmaps,
                    "Code reflectors' reflections in their specular textures, not as their environment maps");
      sub->add_flag("--combine-layers", encode_options.combine_layers,
                    "Code diffuse + specular as one layer (to measure what separate layers gain)");
      sub->add_option(
             "--decimate", encode_options.decimate,
             "Code the textures at 1/2^N of their inferred resolution per axis (faster decoding, lower quality)")
          ->capture_default_str()
          ->check(CLI::Range(0, 16));
      sub->add_flag("--no-evaluate", no_evaluate, "Skip rasterizing the decoded content against the gold frames");
      sub->add_option("--eval-samples", encode_options.eval_samples, "Samples to evaluate (default: all)");
      sub->add_option("--threads", encode_options.threads, "Worker threads (default: all cores)");
    };
    auto* encode = app.add_subcommand("encode", "Compress the inferred textures into one .rfpack");
    encode->add_option("SPACE", encode_options.space_file, "space.json")->required();
    encode->add_option("--work", encode_options.work_dir, "Work directory (with textures from infer)")->required();
    add_encode_options(encode);

    auto* all = app.add_subcommand("all", "render, infer, envmap and encode in one go (each stage resumes)");
    all->add_option("SPACE", encode_options.space_file, "space.json")->required();
    all->add_option("--work", encode_options.work_dir, "Work directory")->required();
    all->add_option("--spp", render_options.spp, "Samples per pixel of the gold render (default: the space's)")
        ->check(CLI::PositiveNumber);
    add_pyramid_weight(all);
    add_encode_options(all);

    std::filesystem::path inspect_file;
    auto* inspect =
        app.add_subcommand("inspect", "Print what an .rfpack holds and its sizes per object, layer and level");
    inspect->add_option("PACK", inspect_file, "content.rfpack")->required();

    compiler::ReportOptions report_options;
    auto* report =
        app.add_subcommand("report", "One self-contained HTML page on headless playback runs against the gold frames");
    report->add_option("SPACE", report_options.space_file, "space.json")->required();
    report->add_option("--work", report_options.work_dir, "Work directory (with the gold renders)")->required();
    report
        ->add_option("--play", report_options.play_dirs,
                     "A `rayfold-play --headless --out` folder (repeat for several packs)")
        ->required()
        ->take_all();
    report->add_option("-o,--out", report_options.out, "The HTML file to write")->required();

    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    cli::apply_log_options(common);
    compiler::GlobalOptions global;
    global.device.device = gpu::parse_device_preference(common.device);
    global.device.validation = common.validation;
    global.device.validation_log = std::make_shared<gpu::ValidationLog>();

    int code = 0;
    if (*space) code = compiler::run_space(space_file);
    if (*preview) code = compiler::run_preview(global, preview_options);
    if (*render) code = compiler::run_render(render_options);
    if (*import) code = compiler::run_import(import_options);
    if (*infer) {
      infer_options.filter = gpu::parse_filter_mode(infer_filter);
      infer_options.baselines = !no_baselines;
      code = compiler::run_infer(global, infer_options);
    }
    if (*envmap) code = compiler::run_envmap(global, envmap_options);
    if (*encode || *all) {
      encode_options.codec = codec::parse_level_codec(encode_codec.c_str());
      encode_options.adaptive = !uniform;
      encode_options.evaluate = !no_evaluate;
    }
    if (*encode) code = compiler::run_encode(global, encode_options);
    if (*all) {
      render_options.space_file = infer_options.space_file = encode_options.space_file;
      envmap_options.space_file = encode_options.space_file;
      render_options.work_dir = infer_options.work_dir = envmap_options.work_dir = encode_options.work_dir;
      render_options.threads = infer_options.threads = encode_options.threads;
      code = compiler::run_render(render_options);
      if (code == 0) code = compiler::run_infer(global, infer_options);
      if (code == 0) code = compiler::run_envmap(global, envmap_options);
      if (code == 0) code = compiler::run_encode(global, encode_options);
    }
    if (*inspect) code = compiler::run_inspect(inspect_file);
    if (*report) code = compiler::run_report(report_options);
    global.device.validation_log->require_empty();
    return code;
  });
}
