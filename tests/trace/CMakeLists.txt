# The gold-standard renderer: BSDF and sampling pieces, analytic render checks (furnaces,
# Fresnel, Beer's law, spherical lights), the layer identities, determinism, the demo scene.
# volume_loader_test reads KHR_materials_volume through tests/support/gltf_writer.
rayfold_add_test(test_trace
  SOURCES bsdf_test.cpp demo_render_test.cpp gold_render_test.cpp ../support/test_scenes.cpp texture_test.cpp
          texture_tracer_test.cpp volume_loader_test.cpp
          ../support/gltf_writer.cpp
  LIBS draco::draco nlohmann_json::nlohmann_json)
