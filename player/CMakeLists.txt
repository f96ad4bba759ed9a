add_executable(rayfold-play main.cpp)
target_include_directories(rayfold-play PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(rayfold-play PRIVATE rayfold_engine)
add_dependencies(rayfold-play rayfold_shaders)
