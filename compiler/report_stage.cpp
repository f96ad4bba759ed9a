// `rayfold-compile report`: one self-contained HTML page about headless playback runs
// (`rayfold-play PACK --headless ... --out DIR`): for the first run its frames beside the gold
// frames of their nearest samples with the PSNR of each and the player's timing; for every run
// the pack's sizes and compression ratio; and a plot of mean played PSNR against compression
// ratio, one point per run. Images are embedded as base64 PNG data URIs and the plot as inline
// SVG, so the file needs nothing beside it; the numbers are also embedded as JSON
// (<script type="application/json" id="rayfold-report">) for scripts and tests.
//
// Every input is read and checked before anything is written, and the page is written
// atomically: a bad input leaves no report.html behind. Same inputs, same bytes.

#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "compiler/gold_frame.h"
#include "compiler/report.h"
#include "compiler/stages.h"
#include "engine/codec/content_raster.h"
#include "engine/codec/rfpack.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/log.h"
#include "engine/image/metrics.h"
#include "engine/image/png.h"
#include "engine/scene/parameter_space.h"

namespace rayfold::compiler {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr int kReportDataVersion = 1;

struct PlayedFrame {
  size_t frame = 0, sample = 0;
  json point;  // continuous sample index per dimension, as the player gave it
  double ms = 0;
  std::map<std::string, double> extra;  // the player's other per-frame figures (stage times ...)
  double mse = 0, psnr_db = 0;
  std::vector<uint8_t> played;  // kept for the first run only (its frames go into the page)
};

struct PlayedRun {
  fs::path dir, pack;
  json timing;
  codec::PackSizes sizes;
  uint64_t counted = 0;  // what encode's target counts: the file less the scene and the space
  double ratio = 0, file_ratio = 0;
  float gamma = 2.2f;
  size_t objects = 0, blocks = 0, images = 0;
  std::vector<PlayedFrame> frames;
  double mean_psnr_db = 0, pooled_psnr_db = 0, min_psnr_db = 0;
};

json db_json(double db) { return std::isfinite(db) ? json(db) : json("inf"); }

std::string db_text(double db) { return std::isfinite(db) ? fmt::format("{:.2f}", db) : std::string("∞"); }

std::string escape(std::string_view text) {
  std::string out;
  for (char c : text) switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  return out;
}

std::string base64(std::span<const uint8_t> bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t n = uint32_t(bytes[i]) << 16 | (i + 1 < bytes.size() ? uint32_t(bytes[i + 1]) << 8 : 0) |
                       (i + 2 < bytes.size() ? uint32_t(bytes[i + 2]) : 0);
    out += kDigits[n >> 18 & 63];
    out += kDigits[n >> 12 & 63];
    out += i + 1 < bytes.size() ? kDigits[n >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? kDigits[n & 63] : '=';
  }
  return out;
}

// An 8-bit RGB frame as a PNG data URI.
std::string png_data_uri(const std::vector<uint8_t>& rgb, int width, int height) {
  std::vector<uint8_t> png;
  const auto append = [](void* context, void* data, int size) {
    auto* out = static_cast<std::vector<uint8_t>*>(context);
    out->insert(out->end(), static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + size);
  };
  if (!stbi_write_png_to_func(append, &png, width, height, 3, rgb.data(), width * 3))
    throw internal_error("PNG encoding of a {}x{} frame failed", width, height);
  return "data:image/png;base64," + base64(png);
}

template <typename T>
T field(const json& j, const char* key, const fs::path& file) {
  if (!j.contains(key)) throw bad_input("timing.json has no \"{}\"", key).in_file(file.string());
  try {
    return j.at(key).get<T>();
  } catch (const json::exception& e) {
    throw bad_input("timing.json's \"{}\" is malformed: {}", key, e.what()).in_file(file.string());
  }
}

class ReportStage {
 public:
  explicit ReportStage(const ReportOptions& options)
      : options_(options), space_(ParameterSpace::load(options.space_file)) {
    if (options.play_dirs.empty()) throw usage_error("give at least one --play DIR");
    width_ = space_.image().width;
    height_ = space_.image().height;
    raw_bytes_ = uint64_t(width_) * uint64_t(height_) * 3 * space_.sample_count();
  }

  int run() {
    for (size_t r = 0; r < options_.play_dirs.size(); ++r) runs_.push_back(read_run(options_.play_dirs[r], r == 0));
    const std::string html = page();
    if (options_.out.has_parent_path()) fs::create_directories(options_.out.parent_path());
    write_text_file_atomic(options_.out, html);
    for (const PlayedRun& run : runs_)
      log::info("report: {} — {:.1f}:1, mean PSNR {} dB over {} frames, {:.2f} ms per frame", run.dir.string(),
                run.ratio, db_text(run.mean_psnr_db), run.frames.size(), run.timing.value("avg_ms", 0.0));
    log::info("report: {} ({} bytes)", options_.out.string(), html.size());
    return 0;
  }

 private:
  // The pack a run names: as given if it exists from here, else relative to the run's folder.
  static fs::path resolve_pack(const fs::path& dir, const fs::path& named) {
    if (named.is_absolute() || fs::exists(named)) return named;
    if (fs::exists(dir / named)) return dir / named;
    return named;
  }

  PlayedRun read_run(const fs::path& dir, bool keep_frames) {
    PlayedRun run;
    run.dir = dir;
    const fs::path timing_file = dir / "timing.json";
    if (!fs::exists(timing_file))
      throw bad_input("{} holds no timing.json: is it a `rayfold-play --headless --out` folder?", dir.string())
          .in_file(timing_file.string());
    try {
      run.timing = json::parse(read_text_file(timing_file));
    } catch (const json::exception& e) {
      throw bad_input("timing.json is not valid JSON: {}", e.what()).in_file(timing_file.string());
    }
    if (!run.timing.is_object()) throw bad_input("timing.json is not a JSON object").in_file(timing_file.string());

    // The pack: its sizes, and that it is content of this space.
    run.pack = resolve_pack(dir, field<std::string>(run.timing, "pack", timing_file));
    const codec::Rfpack pack = codec::Rfpack::open(run.pack);
    const codec::ContentInfo& info = pack.info();
    std::vector<uint32_t> samples;
    for (const Dimension& d : space_.dimensions()) samples.push_back(uint32_t(d.samples));
    if (info.frame_width != uint32_t(width_) || info.frame_height != uint32_t(height_) || info.samples != samples)
      throw bad_input("the pack holds {}x{} frames over {} samples, not content of {} ({}x{}, {} samples)",
                      info.frame_width, info.frame_height, fmt::join(info.samples, "×"), options_.space_file.string(),
                      width_, height_, fmt::join(samples, "×"))
          .in_file(run.pack.string());
    run.sizes = codec::pack_sizes(pack);
    run.counted = run.sizes.file - run.sizes.scene - run.sizes.space;
    run.ratio = double(raw_bytes_) / double(run.counted);
    run.file_ratio = double(raw_bytes_) / double(run.sizes.file);
    run.gamma = info.gamma;
    run.objects = info.objects.size();
    run.blocks = info.blocks.size();
    run.images = info.images.size();

    const int width = field<int>(run.timing, "width", timing_file),
              height = field<int>(run.timing, "height", timing_file);
    if (width != width_ || height != height_)
      throw bad_input("played at {}x{}; the gold frames are {}x{} (play without --size)", width, height, width_,
                      height_)
          .in_file(timing_file.string());
    const json per_frame = field<json>(run.timing, "per_frame", timing_file);
    const size_t count = field<size_t>(run.timing, "frames", timing_file);
    if (!per_frame.is_array() || per_frame.size() != count || count == 0)
      throw bad_input("timing.json's per_frame has {} entries for {} frames",
                      per_frame.is_array() ? per_frame.size() : 0, count)
          .in_file(timing_file.string());

    double sse = 0, sum_db = 0;
    run.min_psnr_db = INFINITY;
    for (size_t i = 0; i < count; ++i) {
      const json& entry = per_frame[i];
      PlayedFrame f;
      f.frame = i;
      try {
        if (entry.at("frame").get<size_t>() != i)
          throw bad_input("per_frame[{}] is frame {}", i, entry.at("frame").get<size_t>());
        f.sample = entry.at("sample").get<size_t>();
        f.ms = entry.at("ms").get<double>();
        f.point = entry.value("point", json::array());
        for (const auto& [key, value] : entry.items())
          if (value.is_number() && key != "frame" && key != "sample" && key != "ms") f.extra[key] = value.get<double>();
        if (entry.contains("stages") && entry["stages"].is_object())
          for (const auto& [key, value] : entry["stages"].items())
            if (value.is_number()) f.extra[key] = value.get<double>();
      } catch (const json::exception& e) {
        throw bad_input("timing.json's per_frame[{}] is malformed: {}", i, e.what()).in_file(timing_file.string());
      } catch (Error& e) {
        throw e.in_file(timing_file.string());
      }
      if (f.sample >= space_.sample_count())
        throw bad_input("frame {} names sample {} of a space of {}", i, f.sample, space_.sample_count())
            .in_file(timing_file.string());
      const std::vector<uint8_t> played = read_frame(dir / fmt::format("frame-{:04}.png", i));
      const std::vector<uint8_t>& gold = gold_frame(f.sample, run.gamma);
      double e = 0;
      for (size_t v = 0; v < played.size(); ++v) e += (double(played[v]) - gold[v]) * (double(played[v]) - gold[v]);
      sse += e;
      f.mse = e / double(played.size());
      f.psnr_db = codec::psnr_8bit(played, gold);
      sum_db += f.psnr_db;
      run.min_psnr_db = std::min(run.min_psnr_db, f.psnr_db);
      if (keep_frames) f.played = played;
      run.frames.push_back(std::move(f));
    }
    run.mean_psnr_db = sum_db / double(count);  // ∞ when any frame equals its gold frame
    run.pooled_psnr_db = psnr_db(sse / (double(count) * double(width_) * double(height_) * 3), 255.0);
    return run;
  }

  std::vector<uint8_t> read_frame(const fs::path& file) const {
    if (!fs::exists(file)) throw bad_input("played frame is missing").in_file(file.string());
    Image image;
    try {
      image = read_png(file, false);
    } catch (Error& e) {
      throw e.in_file(file.string());
    }
    if (image.width() != width_ || image.height() != height_)
      throw bad_input("played frame is {}x{}, not the {}x{} of the gold frames", image.width(), image.height(), width_,
                      height_)
          .in_file(file.string());
    std::vector<uint8_t> rgb(image.pixel_count() * 3);
    for (size_t p = 0; p < image.pixel_count(); ++p)
      for (int c = 0; c < 3; ++c) rgb[p * 3 + size_t(c)] = uint8_t(std::lround(image.pixels()[p][c] * 255.0f));
    return rgb;
  }

  const std::vector<uint8_t>& gold_frame(size_t sample, float gamma) {
    auto it = gold_.find({sample, gamma});
    if (it == gold_.end())
      it = gold_.emplace(std::make_pair(sample, gamma), gold_display_frame(options_.work_dir, sample, gamma)).first;
    return it->second;
  }

  // ---- the page ----

  std::string page() const {
    std::string h;
    h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>Rayfold playback "
         "report</title>\n";
    h += "<style>\n"
         "body{font-family:system-ui,sans-serif;margin:2em;color:#222}\n"
         "table{border-collapse:collapse;margin:0.5em 0 1.5em}\n"
         "th,td{border:1px solid #ccc;padding:3px 8px;text-align:right;vertical-align:middle}\n"
         "th{background:#f2f2f2}\n"
         "td.l,th.l{text-align:left}\n"
         // Wide tables scroll inside their own box instead of widening the page, and cells never
         // wrap, so a row is as tall as its content.
         ".wide{overflow-x:auto;max-width:100%}\n"
         "th,td{white-space:nowrap}\n"
         "img{image-rendering:pixelated;display:block}\n"
         "code{font-size:90%}\n"
         "</style>\n</head>\n<body>\n";
    h += "<h1>Rayfold playback report</h1>\n";
    h += fmt::format(
        "<p>Space <code>{}</code> ({}×{} frames, {} samples: {}), gold renders from <code>{}</code>. Compression "
        "ratios are "
        "against the raw gold frames ({}×{}×3 bytes × {} samples = {} bytes) and count the whole pack except the scene "
        "and "
        "the space, as <code>rayfold-compile encode</code> does. PSNR is over 8-bit RGB display frames, peak 255, each "
        "played frame against the gold frame of its nearest sample.</p>\n",
        escape(options_.space_file.string()), width_, height_, space_.sample_count(), escape(dimension_text()),
        escape(options_.work_dir.string()), width_, height_, space_.sample_count(), raw_bytes_);
    h += summary_table();
    h += "<h2>Quality against compression</h2>\n" + plot();
    h += "<h2>Sizes</h2>\n" + sizes_table();
    h += inference_table();
    h += environment_table();
    h += frames_table(runs_.front());
    for (size_t p = 0; (p = h.find("<table>", p)) != std::string::npos; p += 30)
      h.replace(p, 7, "<div class=\"wide\"><table>");
    for (size_t p = 0; (p = h.find("</table>", p)) != std::string::npos; p += 14) h.replace(p, 8, "</table></div>");
    h += "<script type=\"application/json\" id=\"rayfold-report\">\n";
    std::string data = report_data().dump(1);
    for (size_t p = 0; (p = data.find("</", p)) != std::string::npos; p += 3) data.replace(p, 2, "<\\/");
    h += data + "\n</script>\n</body>\n</html>\n";
    return h;
  }

  // The inferred textures against the gold layers (report.json's infer section): least squares
  // and the two baselines, per object and layer; a baseline that does not apply says why.
  std::string inference_table() const {
    const json report = read_report(options_.work_dir);
    if (!report.contains("infer") || !report["infer"].contains("objects")) return {};
    const json& infer = report["infer"];
    const char* const methods[] = {"least_squares", "forward_mapping", "raytraced_texture"};
    const auto cell = [](const json& psnr, const char* method) -> std::string {
      if (!psnr.contains(method)) return "n/a";
      return psnr[method].is_number() ? fmt::format("{:.2f}", psnr[method].get<double>()) : std::string("exact");
    };
    std::string h =
        "<h2>Inference</h2>\n<table>\n<tr><th class=\"l\">object</th><th class=\"l\">layer</th>"
        "<th>least squares dB</th><th>forward mapping dB</th><th>ray-traced texture dB</th><th>texture</th></tr>\n";
    for (const auto& [object, layers] : infer["objects"].items())
      for (const auto& [layer, l] : layers.items()) {
        const json psnr = l.value("psnr_db", json::object());
        const json texture = l.value("texture", json::array());
        h += fmt::format(
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(object), escape(layer), cell(psnr, methods[0]), cell(psnr, methods[1]), cell(psnr, methods[2]),
            texture.size() == 2 ? fmt::format("{}×{}", texture[0].dump(), texture[1].dump()) : "");
      }
    h += "</table>\n<p>PSNR of each rasterized texture against its segmented gold layer (linear radiance, peak 1), "
         "through the same rendering matrices.";
    if (infer.contains("not_applicable") && infer["not_applicable"].contains("raytraced_texture"))
      h += " Ray-traced texture: not applicable — " +
           escape(infer["not_applicable"]["raytraced_texture"].get<std::string>()) + ".";
    h += "</p>\n";
    for (const json& note : infer.value("notes", json::array()))
      if (note.is_string()) h += "<p>Note: " + escape(note.get<std::string>()) + "</p>\n";
    return h;
  }

  // The reflectors' environment maps (report.json's envmap section): their fit at the sampled
  // views, their impostors, and what the pack spent on them (the encode section).
  std::string environment_table() const {
    const json report = read_report(options_.work_dir);
    if (!report.contains("envmap") || !report["envmap"].contains("reflectors")) return {};
    const json& envmap = report["envmap"];
    const json bytes = report.contains("encode") ? report["encode"].value("bytes_per", json::object()) : json::object();
    const auto db = [](const json& psnr, const char* key) -> std::string {
      return psnr.contains(key) && psnr[key].is_number() ? fmt::format("{:.2f}", psnr[key].get<double>()) : "–";
    };
    std::string h =
        "<h2>Environment maps</h2>\n<table>\n<tr><th class=\"l\">reflector</th><th class=\"l\">near</th>"
        "<th>seen samples</th><th>rows</th><th>local rows</th><th class=\"l\">impostors</th><th>faces</th>"
        "<th>distant dB</th><th>local dB</th><th>specular from maps dB</th><th>specular texture dB</th>"
        "<th>local bytes</th><th>distant bytes</th></tr>\n";
    for (const auto& [name, r] : envmap["reflectors"].items()) {
      std::vector<std::string> near;
      for (const json& n : r.value("near", json::array())) near.push_back(n.get<std::string>());
      const json psnr = r.value("psnr_db", json::object());
      const json impostors = r.value("impostors", json::object());
      const json faces = r.value("face_size", json::object());
      const auto shape = [&](const char* layer) {
        return impostors.contains(layer) ? impostors[layer].value("shape", std::string("?")) : std::string("–");
      };
      const auto coded = [&](const char* layer) -> std::string {
        if (!bytes.contains("objects") || !bytes["objects"].contains(name) || !bytes["objects"][name].contains(layer))
          return "–";
        return std::to_string(bytes["objects"][name][layer].value("bytes", uint64_t{0}));
      };
      h += fmt::format(
          "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">"
          "local {}, distant {}{}</td><td>{} / {}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
          "<td>{}</td></tr>\n",
          escape(name), escape(fmt::format("{}", fmt::join(near, ", "))), r.value("seen_samples", 0),
          r.value("rows", 0), r.value("local_rows", 0), escape(shape("local")), escape(shape("distant")),
          r.value("hull_split", false) ? "; hull split" : "", faces.value("local", 0), faces.value("distant", 0),
          db(psnr, "distant"), db(psnr, "local"), db(psnr, "specular_from_maps"),
          r.contains("specular_texture_psnr_db") && r["specular_texture_psnr_db"].is_number()
              ? fmt::format("{:.2f}", r["specular_texture_psnr_db"].get<double>())
              : "–",
          coded("local"), coded("distant"));
    }
    h += "</table>\n<p>Each map against its own segmented gold layer, and the reflector's specular layer drawn from "
         "them, F·(local + (1 − A)·distant), against the gold specular layer, at the sampled views (linear radiance, "
         "peak 1); bytes are what the last <code>encode</code> spent on each map.</p>\n";
    for (const json& note : envmap.value("notes", json::array()))
      if (note.is_string()) h += "<p>Note: " + escape(note.get<std::string>()) + "</p>\n";
    return h;
  }

  std::string dimension_text() const {
    std::vector<std::string> parts;
    for (const Dimension& d : space_.dimensions()) parts.push_back(fmt::format("{} × {}", d.name, d.samples));
    return fmt::format("{}", fmt::join(parts, ", "));
  }

  std::vector<std::string> stage_keys() const {
    std::set<std::string> keys;
    for (const PlayedRun& run : runs_)
      if (run.timing.contains("stages") && run.timing["stages"].is_object())
        for (const auto& [key, value] : run.timing["stages"].items())
          if (value.is_number()) keys.insert(key);
    return {keys.begin(), keys.end()};
  }

  static std::string ms_of(const json& timing, const std::string& key) {
    return timing.contains(key) && timing[key].is_number() ? fmt::format("{:.2f}", timing[key].get<double>()) : "–";
  }

  std::string summary_table() const {
    const std::vector<std::string> stages = stage_keys();
    std::string h =
        "<h2>Runs</h2>\n<table>\n<tr><th class=\"l\">played</th><th class=\"l\">pack</th><th>ratio</th>"
        "<th>counted bytes</th><th>file bytes</th><th>frames</th><th>mean PSNR dB</th><th>pooled PSNR dB</th>"
        "<th>worst-frame PSNR dB</th><th>avg ms</th><th>median ms</th><th>worst ms</th>";
    for (const std::string& s : stages) h += "<th>" + escape(s) + "</th>";
    h += "<th class=\"l\">cache</th></tr>\n";
    for (const PlayedRun& run : runs_) {
      h += fmt::format(
          "<tr><td class=\"l\"><code>{}</code></td><td "
          "class=\"l\"><code>{}</code></td><td>{:.1f}:1</td><td>{}</td><td>{}</td>"
          "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>",
          escape(run.dir.string()), escape(run.pack.string()), run.ratio, run.counted, run.sizes.file,
          run.frames.size(), db_text(run.mean_psnr_db), db_text(run.pooled_psnr_db), db_text(run.min_psnr_db),
          ms_of(run.timing, "avg_ms"), ms_of(run.timing, "median_ms"), ms_of(run.timing, "worst_ms"));
      const json stage_times = run.timing.value("stages", json::object());
      for (const std::string& s : stages) h += "<td>" + ms_of(stage_times, s) + "</td>";
      std::vector<std::string> cache;
      if (run.timing.contains("cache") && run.timing["cache"].is_object())
        for (const auto& [key, value] : run.timing["cache"].items()) cache.push_back(escape(key + " " + value.dump()));
      h += fmt::format("<td class=\"l\">{}</td></tr>\n", fmt::join(cache, "<br>"));
    }
    h += "</table>\n";
    if (!stages.empty()) h += "<p>Stage columns are the player's per-frame averages in milliseconds.</p>\n";
    return h;
  }

  std::string sizes_table() const {
    size_t levels = 0;
    for (const PlayedRun& run : runs_) levels = std::max(levels, run.sizes.per_level.size());
    std::string h =
        "<table>\n<tr><th class=\"l\">pack</th><th>objects</th><th>blocks</th><th>images</th><th>diffuse</th>"
        "<th>specular</th><th>maps</th>";
    for (size_t l = 0; l < levels; ++l) h += fmt::format("<th>level {}{}</th>", l, l == 0 ? " (top)" : "");
    h += "<th>metadata</th><th>counted</th><th>scene</th><th>space</th><th>file</th></tr>\n";
    for (const PlayedRun& run : runs_) {
      h += fmt::format(
          "<tr><td class=\"l\"><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
          "<td>{}</td>",
          escape(run.pack.string()), run.objects, run.blocks, run.images, run.sizes.per_layer[0],
          run.sizes.per_layer[1], run.sizes.per_layer[2] + run.sizes.per_layer[3]);
      for (size_t l = 0; l < levels; ++l)
        h += l < run.sizes.per_level.size() ? fmt::format("<td>{}</td>", run.sizes.per_level[l]) : "<td>–</td>";
      h += fmt::format("<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                       run.sizes.info + run.sizes.overhead, run.counted, run.sizes.scene, run.sizes.space,
                       run.sizes.file);
    }
    h += "</table>\n<p>Bytes. Layers and levels count the coded level images (levels from the top of the "
         "parameter-space "
         "pyramids); metadata is the content info and the container; counted = images + metadata, what the ratio is "
         "against.</p>\n";
    return h;
  }

  // Mean played PSNR against compression ratio (log scale), one point per run; a run whose mean
  // is infinite (a frame equal to its gold frame) is drawn at the top edge, marked ∞.
  std::string plot() const {
    constexpr double W = 640, H = 360, left = 64, right = 24, top = 24, bottom = 48;
    double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
    for (const PlayedRun& run : runs_) {
      x_lo = std::min(x_lo, std::log2(run.ratio));
      x_hi = std::max(x_hi, std::log2(run.ratio));
      if (std::isfinite(run.mean_psnr_db)) {
        y_lo = std::min(y_lo, run.mean_psnr_db);
        y_hi = std::max(y_hi, run.mean_psnr_db);
      }
    }
    if (!std::isfinite(y_lo)) y_lo = y_hi = 40;
    y_lo = std::floor(y_lo - 1);
    y_hi = std::ceil(y_hi + 1);
    const double y_step = y_hi - y_lo > 20 ? 5 : y_hi - y_lo > 8 ? 2 : 1;
    y_lo = std::floor(y_lo / y_step) * y_step;
    y_hi = std::ceil(y_hi / y_step) * y_step;
    x_lo = std::floor(x_lo - 0.25);
    x_hi = std::ceil(x_hi + 0.25);
    const auto px = [&](double log_ratio) { return left + (log_ratio - x_lo) / (x_hi - x_lo) * (W - left - right); };
    const auto py = [&](double db) { return top + (y_hi - std::min(db, y_hi)) / (y_hi - y_lo) * (H - top - bottom); };

    std::string s = fmt::format(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" "
        "font-family=\"sans-serif\" font-size=\"12\">\n",
        W, H, W, H);
    s += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#888\"/>\n", left, top,
                     W - left - right, H - top - bottom);
    for (double y = y_lo; y <= y_hi + 1e-9; y += y_step)
      s += fmt::format(
          "<line x1=\"{0:.1f}\" x2=\"{1:.1f}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" stroke=\"#eee\"/>"
          "<text x=\"{3:.1f}\" y=\"{4:.1f}\" text-anchor=\"end\">{5:g}</text>\n",
          left, W - right, py(y), left - 6, py(y) + 4, y);
    for (double x = x_lo; x <= x_hi + 1e-9; x += 1)
      s += fmt::format(
          "<line x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"{1:.1f}\" y2=\"{2:.1f}\" stroke=\"#eee\"/>"
          "<text x=\"{0:.1f}\" y=\"{3:.1f}\" text-anchor=\"middle\">{4:g}:1</text>\n",
          px(x), top, H - bottom, H - bottom + 16, std::exp2(x));
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">compression ratio (log scale)</text>\n",
                     left + (W - left - right) / 2, H - 10);
    s += fmt::format(
        "<text x=\"14\" y=\"{:.1f}\" text-anchor=\"middle\" transform=\"rotate(-90 14 {:.1f})\">mean played PSNR "
        "vs. gold (dB)</text>\n",
        top + (H - top - bottom) / 2, top + (H - top - bottom) / 2);
    std::vector<const PlayedRun*> sorted;
    for (const PlayedRun& run : runs_) sorted.push_back(&run);
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const PlayedRun* a, const PlayedRun* b) { return a->ratio < b->ratio; });
    std::vector<std::string> points;
    for (const PlayedRun* run : sorted)
      points.push_back(fmt::format("{:.1f},{:.1f}", px(std::log2(run->ratio)), py(run->mean_psnr_db)));
    if (points.size() > 1)
      s += fmt::format("<polyline points=\"{}\" fill=\"none\" stroke=\"#36c\" stroke-width=\"1.5\"/>\n",
                       fmt::join(points, " "));
    for (const PlayedRun* run : sorted) {
      const double x = px(std::log2(run->ratio)), y = py(run->mean_psnr_db);
      s += fmt::format(
          "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"4\" fill=\"#36c\"><title>{}: {:.1f}:1, {} dB</title></circle>"
          "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\">{} dB</text>\n",
          x, y, escape(run->dir.filename().string()), run->ratio, db_text(run->mean_psnr_db), x + 7, y - 6,
          db_text(run->mean_psnr_db));
    }
    s += "</svg>\n";
    return s;
  }

  std::string frames_table(const PlayedRun& run) const {
    std::set<std::string> extra_keys;
    for (const PlayedFrame& f : run.frames)
      for (const auto& [key, value] : f.extra) extra_keys.insert(key);
    std::string h = fmt::format(
        "<h2>Frames of <code>{}</code></h2>\n<table>\n<tr><th>frame</th><th>sample</th><th>point</th>"
        "<th class=\"l\">gold</th><th class=\"l\">played</th><th>PSNR dB</th><th>ms</th>",
        escape(run.dir.string()));
    for (const std::string& k : extra_keys) h += "<th>" + escape(k) + "</th>";
    h += "</tr>\n";
    const int zoom = width_ < 320 ? 2 : 1;  // small frames shown at twice their size, pixels kept sharp
    for (const PlayedFrame& f : run.frames) {
      std::vector<std::string> point;
      for (const json& v : f.point)
        point.push_back(v.is_number() ? fmt::format("{:.2f}", v.get<double>()) : escape(v.dump()));
      h += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"l\"><img alt=\"gold frame of sample {}\" width=\"{}\" "
          "height=\"{}\" src=\"{}\"></td><td class=\"l\"><img alt=\"played frame {}\" width=\"{}\" height=\"{}\" "
          "src=\"{}\"></td><td>{}</td><td>{:.2f}</td>",
          f.frame, f.sample, fmt::join(point, ", "), f.sample, width_ * zoom, height_ * zoom,
          png_data_uri(gold_.at({f.sample, run.gamma}), width_, height_), f.frame, width_ * zoom, height_ * zoom,
          png_data_uri(f.played, width_, height_), db_text(f.psnr_db), f.ms);
      for (const std::string& k : extra_keys)
        h += !f.extra.count(k)                            ? std::string("<td>–</td>")
             : f.extra.at(k) == std::floor(f.extra.at(k)) ? fmt::format("<td>{:.0f}</td>", f.extra.at(k))
                                                          : fmt::format("<td>{:.2f}</td>", f.extra.at(k));
      h += "</tr>\n";
    }
    h += "</table>\n";
    return h;
  }

  json report_data() const {
    json runs = json::array();
    for (const PlayedRun& run : runs_) {
      json frames = json::array();
      for (const PlayedFrame& f : run.frames)
        frames.push_back(
            {{"frame", f.frame}, {"sample", f.sample}, {"psnr_db", db_json(f.psnr_db)}, {"mse", f.mse}, {"ms", f.ms}});
      runs.push_back({{"dir", run.dir.string()},
                      {"pack", run.pack.string()},
                      {"file_bytes", run.sizes.file},
                      {"bytes", run.counted},
                      {"scene_bytes", run.sizes.scene},
                      {"space_bytes", run.sizes.space},
                      {"metadata_bytes", run.sizes.info + run.sizes.overhead},
                      {"ratio", run.ratio},
                      {"file_ratio", run.file_ratio},
                      {"layers",
                       {{"diffuse", run.sizes.per_layer[0]},
                        {"specular", run.sizes.per_layer[1]},
                        {"local", run.sizes.per_layer[2]},
                        {"distant", run.sizes.per_layer[3]}}},
                      {"levels", run.sizes.per_level},
                      {"frames", run.frames.size()},
                      {"mean_psnr_db", db_json(run.mean_psnr_db)},
                      {"pooled_psnr_db", db_json(run.pooled_psnr_db)},
                      {"min_psnr_db", db_json(run.min_psnr_db)},
                      {"avg_ms", run.timing.value("avg_ms", json())},
                      {"median_ms", run.timing.value("median_ms", json())},
                      {"worst_ms", run.timing.value("worst_ms", json())},
                      {"stages", run.timing.value("stages", json::object())},
                      {"per_frame", frames}});
    }
    return {{"version", kReportDataVersion},
            {"space", options_.space_file.string()},
            {"work", options_.work_dir.string()},
            {"width", width_},
            {"height", height_},
            {"samples", space_.sample_count()},
            {"raw_bytes", raw_bytes_},
            {"runs", runs}};
  }

  const ReportOptions& options_;
  ParameterSpace space_;
  int width_ = 0, height_ = 0;
  uint64_t raw_bytes_ = 0;
  std::vector<PlayedRun> runs_;
  std::map<std::pair<size_t, float>, std::vector<uint8_t>> gold_;
};

}  // namespace

int run_report(const ReportOptions& options) { return ReportStage(options).run(); }

}  // namespace rayfold::compiler
