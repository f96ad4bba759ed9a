add_library(rayfold_core STATIC
  error.cpp
  file_io.cpp
  hash.cpp
  log.cpp
  progress.cpp
  thread_pool.cpp)
target_include_directories(rayfold_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rayfold_core
  PUBLIC rayfold_options fmt::fmt Threads::Threads
  PRIVATE PkgConfig::XXHASH)
