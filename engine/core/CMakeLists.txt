add_library(rayfold_core STATIC
  command_line.cpp
  error.cpp
  file_io.cpp
  hash.cpp
  log.cpp
  program.cpp
  progress.cpp
  thread_pool.cpp)
target_include_directories(rayfold_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rayfold_core
  PUBLIC rayfold_options fmt::fmt Threads::Threads CLI11::CLI11
  PRIVATE PkgConfig::XXHASH)
