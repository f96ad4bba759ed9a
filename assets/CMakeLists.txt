# The demo scene generator, and the build step that runs it so programs and tests find the
# demo at ${CMAKE_BINARY_DIR}/assets/demo/{demo.glb,space.json,space-small.json} and the glass room
# (glass-room.glb, glass-room.json) and the mirror room (mirror-room.glb, mirror-room.json) beside it.
add_executable(rayfold-make-demo make_demo.cpp demo_meshes.cpp demo_textures.cpp)
target_link_libraries(rayfold-make-demo PRIVATE rayfold_options rayfold_core rayfold_tinygltf glm::glm)

set(RAYFOLD_DEMO_DIR ${CMAKE_BINARY_DIR}/assets/demo)
set(RAYFOLD_DEMO_SPACES ${CMAKE_CURRENT_SOURCE_DIR}/demo/space.json ${CMAKE_CURRENT_SOURCE_DIR}/demo/space-small.json
                        ${CMAKE_CURRENT_SOURCE_DIR}/demo/glass-room.json ${CMAKE_CURRENT_SOURCE_DIR}/demo/mirror-room.json)
add_custom_command(
  OUTPUT ${RAYFOLD_DEMO_DIR}/demo.glb ${RAYFOLD_DEMO_DIR}/space.json ${RAYFOLD_DEMO_DIR}/space-small.json
         ${RAYFOLD_DEMO_DIR}/glass-room.glb ${RAYFOLD_DEMO_DIR}/glass-room.json
         ${RAYFOLD_DEMO_DIR}/mirror-room.glb ${RAYFOLD_DEMO_DIR}/mirror-room.json
  COMMAND rayfold-make-demo ${RAYFOLD_DEMO_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${RAYFOLD_DEMO_SPACES} ${RAYFOLD_DEMO_DIR}
  DEPENDS rayfold-make-demo ${RAYFOLD_DEMO_SPACES}
  COMMENT "Generating the demo scene in ${RAYFOLD_DEMO_DIR}"
  VERBATIM)
add_custom_target(rayfold_demo_assets ALL
  DEPENDS ${RAYFOLD_DEMO_DIR}/demo.glb ${RAYFOLD_DEMO_DIR}/space.json ${RAYFOLD_DEMO_DIR}/space-small.json
          ${RAYFOLD_DEMO_DIR}/glass-room.glb ${RAYFOLD_DEMO_DIR}/glass-room.json
          ${RAYFOLD_DEMO_DIR}/mirror-room.glb ${RAYFOLD_DEMO_DIR}/mirror-room.json)
