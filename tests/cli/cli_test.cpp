// The programs as a user runs them: help, exit codes, one-line errors for bad input, and
// the preview stage end to end on the small demo space (lavapipe, validation on).

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "engine/image/png.h"
#include "tests/support/gltf_writer.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;

struct CommandResult {
  int code;
  std::string output;
};

CommandResult run(const std::string& program, const std::string& args) {
  CommandResult r;
  r.code = test::run_command(test::program(program).string() + " " + args, &r.output);
  return r;
}

int count_lines(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

// A failing command prints exactly one line, naming the program.
void expect_one_line_error(const CommandResult& r, int code, const std::string& needle,
                           const std::string& program = "rayfold-compile") {
  EXPECT_EQ(r.code, code) << r.output;
  EXPECT_EQ(count_lines(r.output), 1) << r.output;
  EXPECT_EQ(r.output.rfind(program + ": error: ", 0), 0u) << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.output;
}

void write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

std::string small_space() { return (test::source_dir() / "assets/demo/space-small.json").string(); }

// A space over a one-object glTF scene written by the test, with the given dimensions.
fs::path write_space(const test::ScratchDir& dir, const std::string& dimensions, bool with_uvs = true) {
  test::GltfWriter writer;
  const int mesh = writer.add_mesh(test::make_torus(8, 6, 1.0f, 0.3f), "torus", with_uvs);
  writer.add_node({{"name", "torus"}, {"mesh", mesh}});
  writer.doc()["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}}}}};
  writer.add_node({{"name", "camera"}, {"camera", 0}, {"translation", {0, 0, 4}}});
  writer.write_glb(dir / "scene.glb");
  write(dir / "space.json", R"({"version": 1, "scene": "scene.glb", "image": {"width": 32, "height": 24},
    "samples_per_pixel": 4, "dimensions": [)" +
                                dimensions + "]}");
  return dir / "space.json";
}

TEST(Cli, HelpExitsZero) {
  for (const std::string program : {"rayfold-compile", "rayfold-play"}) {
    const CommandResult r = run(program, "--help");
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("--device"), std::string::npos) << r.output;
  }
  const CommandResult sub = run("rayfold-compile", "preview --help");
  EXPECT_EQ(sub.code, 0);
  EXPECT_NE(sub.output.find("--samples"), std::string::npos) << sub.output;
}

TEST(Cli, UsageErrorsExit64) {
  expect_one_line_error(run("rayfold-compile", ""), 64, "subcommand");
  expect_one_line_error(run("rayfold-compile", "frobnicate"), 64, "frobnicate");
  expect_one_line_error(run("rayfold-compile", "--device tpu space x.json"), 64, "tpu");
  expect_one_line_error(run("rayfold-play", "--bogus devices"), 64, "bogus", "rayfold-play");
  test::ScratchDir dir;
  expect_one_line_error(run("rayfold-compile",
                            "preview " + small_space() + " --samples 0-99 --out " + dir.path().string()),
                        64, "out of range");
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(Cli, MissingSpaceFileIsBadInput) {
  expect_one_line_error(run("rayfold-compile", "space /nonexistent/space.json"), 65, "/nonexistent/space.json");
}

TEST(Cli, MalformedGltfIsBadInput) {
  test::ScratchDir dir;
  write(dir / "broken.gltf", R"({"asset": {"version": "2.0"}, "meshes": [{"primitives": [)");
  write(dir / "space.json", R"({"version": 1, "scene": "broken.gltf", "image": {"width": 8, "height": 8},
    "dimensions": [{"name": "t", "kind": "animation", "samples": 2, "animation": "a"}]})");
  expect_one_line_error(run("rayfold-compile", "space " + (dir / "space.json").string()), 65, "broken.gltf");
}

TEST(Cli, MeshWithoutTexcoordsIsBadInput) {
  test::ScratchDir dir;
  const fs::path space = write_space(dir, R"({"name": "spin", "kind": "node_rotation", "samples": 4, "node": "torus",
    "axis": [0, 1, 0], "start_deg": 0, "end_deg": 360})",
                                     /*with_uvs=*/false);
  expect_one_line_error(run("rayfold-compile", "space " + space.string()), 65, "TEXCOORD_0");
}

TEST(Cli, SpaceErrorsAreBadInput) {
  struct Case {
    std::string dimension, needle;
  };
  const std::vector<Case> cases = {
      {R"({"name": "a", "kind": "orbitt", "samples": 4})", "orbitt"},
      {R"({"name": "a", "kind": "node_rotation", "samples": -3, "node": "torus", "axis": [0,1,0], "start_deg": 0, "end_deg": 90})",
       "samples"},
      {R"({"name": "a", "kind": "animation", "samples": 4, "animation": "no_such_animation"})", "no_such_animation"},
  };
  for (const Case& c : cases) {
    test::ScratchDir dir;
    const fs::path space = write_space(dir, c.dimension);
    SCOPED_TRACE(c.dimension);
    expect_one_line_error(run("rayfold-compile", "space " + space.string()), 65, c.needle);
  }
}

TEST(Cli, SpaceSummaryOfTheSmallDemo) {
  const CommandResult r = run("rayfold-compile", "space " + small_space());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("32 parameter samples"), std::string::npos) << r.output;
}

TEST(Cli, PreviewWritesFramesAndReport) {
  test::ScratchDir dir;
  const CommandResult r = run("rayfold-compile", "--device cpu --validation preview " + small_space() +
                                                     " --samples 0,31 --out " + dir.path().string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* name : {"preview_0000.png", "preview_0031.png", "preview.json"})
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  const Image first = read_png(dir / "preview_0000.png", /*decode_srgb=*/false);
  const Image last = read_png(dir / "preview_0031.png", /*decode_srgb=*/false);
  ASSERT_EQ(first.width(), 160);
  ASSERT_EQ(first.height(), 120);
  // The scene fills the view (room walls), and the two samples see it from different places.
  int lit = 0, differing = 0;
  for (size_t i = 0; i < first.pixel_count(); ++i) {
    lit += first.pixels()[i].x + first.pixels()[i].y + first.pixels()[i].z > 0.05f;
    differing += std::abs(first.pixels()[i].x - last.pixels()[i].x) > 0.02f;
  }
  EXPECT_GT(lit, static_cast<int>(first.pixel_count() * 9 / 10));
  EXPECT_GT(differing, static_cast<int>(first.pixel_count() / 10));

  // preview.json (docs/cli.md): the frames in order with their files and parameter values, here
  // sample 0 (view 0 of 8, light 0 of 4: −40°, −35°) and 31 (view 7, light 3: +40°, +35°).
  const nlohmann::json report = nlohmann::json::parse(read_text_file(dir / "preview.json"));
  EXPECT_EQ(report.at("version").get<int>(), 1);
  EXPECT_EQ(report.at("space").get<std::string>(), small_space());
  EXPECT_NE(report.at("device").get<std::string>().find("llvmpipe"), std::string::npos) << report.dump();
  EXPECT_EQ(report.at("width").get<int>(), 160);
  EXPECT_EQ(report.at("height").get<int>(), 120);
  const nlohmann::json& frames = report.at("frames");
  ASSERT_EQ(frames.size(), 2u) << report.dump();
  const struct {
    int sample;
    const char* file;
    double view, light;
  } expected[] = {{0, "preview_0000.png", -40, -35}, {31, "preview_0031.png", 40, 35}};
  double total_ms = 0;
  for (size_t i = 0; i < 2; ++i) {
    const nlohmann::json& f = frames[i];
    SCOPED_TRACE(f.dump());
    EXPECT_EQ(f.at("sample").get<int>(), expected[i].sample);
    EXPECT_EQ(f.at("file").get<std::string>(), expected[i].file);
    ASSERT_EQ(f.at("parameters").size(), 2u);
    EXPECT_NEAR(f.at("parameters")[0].get<double>(), expected[i].view, 1e-9);
    EXPECT_NEAR(f.at("parameters")[1].get<double>(), expected[i].light, 1e-9);
    EXPECT_GE(f.at("ms").get<double>(), 0.0);
    total_ms += f.at("ms").get<double>();
  }
  EXPECT_NEAR(report.at("avg_ms").get<double>(), total_ms / 2, 1e-9);
}

TEST(Cli, DevicesListsLavapipe) {
  const CommandResult r = run("rayfold-play", "--device cpu --validation devices");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("* llvmpipe"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace rayfold
