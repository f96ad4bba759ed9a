// rayfold-bench-infer: texture inference's figures on a real compile (docs/design.md, "Figures"):
// PSNR of least squares against the forward-mapping and ray-traced-texture baselines, capture
// renderings, CG iterations, the seconds per sample of capture, solve and baselines against the
// gold render of the same samples, and each program's peak resident memory. It runs the programs a user runs —
// `rayfold-compile render`, then `infer` — in one work directory (reused: both stages skip what is up to date) and
// reads their report.

#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/core/command_line.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/log.h"
#include "engine/core/program.h"
#include "tests/bench/bench_commands.h"

namespace rayfold {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct BenchOptions {
  fs::path space;
  // One diffuse group of the demo: the 8 viewpoints of its first block at the first light.
  std::string samples = "0-7";
  int spp = 0;  // 0: the space's
  std::string filter = "anisotropic";
  int baseline_spp = 16;
  fs::path work = "bench-results/infer-work";
  fs::path out = "bench-results/infer.json";
};

using shell::quoted;
using shell::run;

int bench(const BenchOptions& o, const cli::CommonOptions& common) {
  const fs::path compile = executable_directory() / "rayfold-compile";
  const std::string device = fmt::format(" --device {}{}", common.device, common.validation ? " --validation" : "");
  const std::string common_args = fmt::format("{} --work {} --samples {}", quoted(o.space), quoted(o.work), o.samples);
  const double mib = 1024.0 * 1024.0;
  const double render_mib = double(run(fmt::format("{}{} render {}{}", quoted(compile), device, common_args,
                                                   o.spp ? fmt::format(" --spp {}", o.spp) : ""))) /
                            mib;
  const double infer_mib = double(run(fmt::format("{}{} infer {} --filter {} --baseline-spp {}", quoted(compile),
                                                  device, common_args, o.filter, o.baseline_spp))) /
                           mib;
  const json report = json::parse(read_text_file(o.work / "report.json"));
  const json& infer = report.at("infer");
  const json& render = report.at("render");

  json objects = json::object();
  std::string table =
      "| object | layer | texture | least squares | forward mapping | ray-traced texture | renderings | wide pixels "
      "| CG iterations |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& [object, layers] : infer.at("objects").items())
    for (const auto& [layer, s] : layers.items()) {
      const json& p = s.at("psnr_db");
      // null: no error at all, e.g. the diffuse layer of a mirror is black and stays so.
      if (p.at("least_squares").is_null()) continue;
      const double ls = p.at("least_squares"), fm = p.at("forward_mapping"), rt = p.at("raytraced_texture");
      objects[object][layer] = {{"psnr_db", p},
                                {"gain_over_forward_mapping_db", ls - fm},
                                {"gain_over_raytraced_texture_db", ls - rt}};
      table += fmt::format(
          "| {} | {} | {}×{} | {:.2f} dB | {:.2f} dB ({:+.2f}) | {:.2f} dB ({:+.2f}) | {:.0f} | {:.2f}% | {:.0f} |\n",
          object, layer, s.at("texture").at(0).get<int>(), s.at("texture").at(1).get<int>(), ls, fm, ls - fm, rt,
          ls - rt, s.at("renderings_per_sample").get<double>(), 100 * s.value("wide_pixel_share", 0.0),
          s.at("cg_iterations").get<double>());
    }
  const double capture = infer.at("seconds_per_sample").at("capture"),
               solve = infer.at("seconds_per_sample").at("solve"),
               baselines = infer.at("seconds_per_sample").at("baselines");
  const double gold = render.at("seconds_per_sample");
  const json result = {{"benchmark", "infer"},
                       {"space", o.space.string()},
                       {"samples", o.samples},
                       {"filter", infer.at("filter")},
                       {"width", render.at("width")},
                       {"height", render.at("height")},
                       {"gold_samples_per_pixel", render.at("samples_per_pixel")},
                       {"baseline_samples_per_texel", infer.at("baseline_samples_per_texel")},
                       {"seconds_per_sample",
                        {{"capture", capture}, {"solve", solve}, {"baselines", baselines}, {"gold_render", gold}}},
                       {"peak_resident_mib", {{"render", render_mib}, {"infer", infer_mib}}},
                       {"renderings_per_sample", infer.at("renderings_per_sample")},
                       {"wide_pixel_share", infer.at("wide_pixel_share")},
                       {"fraction_of_gold_render", (capture + solve) / gold},
                       {"psnr_db", infer.at("psnr_db")},
                       {"objects", objects}};
  write_text_file_atomic(o.out, result.dump(2) + "\n");
  const json& pooled = infer.at("psnr_db");
  table +=
      fmt::format("| all | both | | {:.2f} dB | {:.2f} dB ({:+.2f}) | {:.2f} dB ({:+.2f}) | {:.0f} | {:.2f}% | |\n",
                  pooled.at("least_squares").get<double>(), pooled.at("forward_mapping").get<double>(),
                  pooled.at("least_squares").get<double>() - pooled.at("forward_mapping").get<double>(),
                  pooled.at("raytraced_texture").get<double>(),
                  pooled.at("least_squares").get<double>() - pooled.at("raytraced_texture").get<double>(),
                  infer.at("renderings_per_sample").get<double>(), 100 * infer.at("wide_pixel_share").get<double>());
  const std::string summary = fmt::format(
      "{}×{}, {} filtering, samples {}: capture {:.2f} s + solve {:.2f} s per sample = {:.0f}% of the gold render "
      "({:.1f} s at {} spp); baselines {:.2f} s per sample; peak resident memory: render {:.0f} MiB, infer {:.0f} "
      "MiB\n\n",
      render.at("width").get<int>(), render.at("height").get<int>(), infer.at("filter").get<std::string>(), o.samples,
      capture, solve, 100 * (capture + solve) / gold, gold, render.at("samples_per_pixel").get<int>(), baselines,
      render_mib, infer_mib);
  write_text_file_atomic(fs::path(o.out).replace_extension(".md"), summary + table);
  fmt::print("{}{}", summary, table);
  return 0;
}

}  // namespace
}  // namespace rayfold

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-bench-infer", [&] {
    CLI::App app{
        "Texture inference figures: PSNR against the baselines, capture and solve time against the gold render.",
        "rayfold-bench-infer"};
    cli::CommonOptions common;
    cli::add_common_options(app, common);
    BenchOptions o;
    app.add_option("--space", o.space, "space.json")->required();
    app.add_option("--samples", o.samples, "Samples to render and infer")->capture_default_str();
    app.add_option("--spp", o.spp, "Gold samples per pixel (default: the space's)");
    app.add_option("--filter", o.filter, "Texture filter")->capture_default_str();
    app.add_option("--baseline-spp", o.baseline_spp, "Paths per texel of the ray-traced baseline")
        ->capture_default_str();
    app.add_option("--work", o.work, "Work directory (reused between runs)")->capture_default_str();
    app.add_option("--out", o.out, "Result JSON (a .md beside it)")->capture_default_str();
    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    cli::apply_log_options(common);
    return bench(o, common);
  });
}
