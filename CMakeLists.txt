cmake_minimum_required(VERSION 3.25)
# CXX must be enabled before find_package(embree): its config checks the C++ compiler.
project(Rayfold VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(RAYFOLD_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
set(RAYFOLD_SANITIZE "" CACHE STRING "Build with a sanitizer: address or undefined (empty = none)")
set_property(CACHE RAYFOLD_SANITIZE PROPERTY STRINGS "" address undefined)
option(RAYFOLD_BUILD_TESTS "Build the GoogleTest suite" ON)

# Programs, tests and compiled shaders share one tree that mirrors an install:
# bin/ for executables and share/rayfold/shaders/ for SPIR-V, found relative to the executable.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(RAYFOLD_SHADER_OUTPUT_DIR ${CMAKE_BINARY_DIR}/share/rayfold/shaders)

# Sanitizer flags apply to everything we compile, third-party glue included, so that e.g.
# tinygltf's Draco path is instrumented too; warnings apply to our own code only.
add_library(rayfold_sanitizers INTERFACE)
if(RAYFOLD_SANITIZE STREQUAL "address")
  target_compile_options(rayfold_sanitizers INTERFACE -fsanitize=address -fno-omit-frame-pointer)
  target_link_options(rayfold_sanitizers INTERFACE -fsanitize=address)
elseif(RAYFOLD_SANITIZE STREQUAL "undefined")
  target_compile_options(rayfold_sanitizers INTERFACE -fsanitize=undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(rayfold_sanitizers INTERFACE -fsanitize=undefined)
elseif(NOT RAYFOLD_SANITIZE STREQUAL "")
  message(FATAL_ERROR "RAYFOLD_SANITIZE must be empty, 'address' or 'undefined', not '${RAYFOLD_SANITIZE}'")
endif()

add_library(rayfold_options INTERFACE)
target_compile_options(rayfold_options INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${RAYFOLD_WERROR}>:-Werror>)
target_link_libraries(rayfold_options INTERFACE rayfold_sanitizers)

find_package(Threads REQUIRED)
find_package(Vulkan REQUIRED COMPONENTS glslangValidator)
find_package(embree 3 REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(draco REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(glm REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

include(cmake/Shaders.cmake)
include(cmake/LinkRules.cmake)

add_subdirectory(third_party)
add_subdirectory(shaders)
add_subdirectory(engine)
add_subdirectory(assets)
add_subdirectory(compiler)
add_subdirectory(player)

if(RAYFOLD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
