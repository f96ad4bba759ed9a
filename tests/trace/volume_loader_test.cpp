// KHR_materials_volume through load_gltf: the attenuation the renderer's Beer's law uses.

#include <cmath>

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "engine/scene/scene.h"
#include "tests/support/gltf_writer.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

using nlohmann::json;

std::filesystem::path write_with_materials(const test::ScratchDir& dir, json materials) {
  test::GltfWriter w;
  const int mesh = w.add_mesh(test::make_torus(6, 4, 1.0f, 0.25f), "m");
  w.add_node({{"name", "a"}, {"mesh", mesh}});
  w.doc()["materials"] = std::move(materials);
  w.doc()["meshes"][0]["primitives"][0]["material"] = 0;
  w.write_gltf(dir / "scene.gltf");
  return dir / "scene.gltf";
}

TEST(GltfVolume, AttenuationIsReadAndDefaultsToNone) {
  test::ScratchDir dir;
  const auto path = write_with_materials(
      dir,
      json::array(
          {{{"name", "tinted"},
            {"extensions",
             {{"KHR_materials_transmission", {{"transmissionFactor", 1.0}}},
              {"KHR_materials_volume",
               {{"thicknessFactor", 0.1}, {"attenuationDistance", 0.25}, {"attenuationColor", {0.5, 0.75, 1.0}}}}}}}}));
  const Scene scene = load_gltf(path.string());
  const Material& m = scene.material_of(scene.objects[0]);
  EXPECT_FLOAT_EQ(m.attenuation_distance, 0.25f);
  EXPECT_EQ(m.attenuation_color, glm::vec3(0.5f, 0.75f, 1.0f));

  const Material plain;
  EXPECT_TRUE(std::isinf(plain.attenuation_distance));
  EXPECT_EQ(plain.attenuation_color, glm::vec3(1.0f));
}

TEST(GltfVolume, NonPositiveDistanceIsBadInput) {
  test::ScratchDir dir;
  const auto path =
      write_with_materials(dir,
                           json::array({{{"name", "bad"},
                                         {"extensions", {{"KHR_materials_volume", {{"attenuationDistance", 0.0}}}}}}}));
  try {
    load_gltf(path.string());
    ADD_FAILURE() << "expected a bad-input error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_NE(std::string(e.what()).find("attenuationDistance"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rayfold
