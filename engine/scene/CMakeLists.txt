add_library(rayfold_scene STATIC
  animation.cpp
  draco_check.cpp
  glb_packing.cpp
  gltf_loader.cpp
  gltf_uri.cpp
  impostor.cpp
  parameter_space.cpp
  scene.cpp)
target_link_libraries(rayfold_scene
  PUBLIC rayfold_image rayfold_core glm::glm
  # tinygltf stays private: only the .cpp files include it (for its data: URIs and paths), no header exposes it.
  PRIVATE rayfold_tinygltf nlohmann_json::nlohmann_json)
