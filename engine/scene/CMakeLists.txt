add_library(rayfold_scene STATIC
  animation.cpp
  draco_check.cpp
  gltf_loader.cpp
  parameter_space.cpp
  scene.cpp)
target_link_libraries(rayfold_scene
  PUBLIC rayfold_image rayfold_core glm::glm
  # tinygltf stays private: only gltf_loader.cpp and draco_check.cpp include it, no header exposes it.
  PRIVATE rayfold_tinygltf nlohmann_json::nlohmann_json)
