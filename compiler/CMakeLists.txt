add_executable(rayfold-compile
  encode_stage.cpp
  envmap_files.cpp
  envmap_stage.cpp
  gold_frame.cpp
  import_stage.cpp
  inspect_stage.cpp
  infer_stage.cpp
  main.cpp
  preview_stage.cpp
  render_stage.cpp
  report_stage.cpp
  report.cpp
  space_stage.cpp
  work_dir.cpp)
target_include_directories(rayfold-compile PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(rayfold-compile PRIVATE rayfold_engine nlohmann_json::nlohmann_json PkgConfig::STB)
add_dependencies(rayfold-compile rayfold_shaders)
