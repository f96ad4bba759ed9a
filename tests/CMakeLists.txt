include(GoogleTest)
find_package(GTest REQUIRED)

# rayfold_add_test(NAME SOURCES a.cpp ... [LABELS vulkan e2e] [LIBS extra])
# Each test case becomes its own ctest entry carrying the labels (unit tests get 'unit').
function(rayfold_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LABELS;LIBS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE rayfold_engine rayfold_test_support GTest::gtest ${ARG_LIBS})
  add_dependencies(${name} rayfold_shaders)
  gtest_discover_tests(${name}
    PROPERTIES LABELS "${ARG_LABELS}"
    DISCOVERY_TIMEOUT 120)
endfunction()

add_subdirectory(support)
add_subdirectory(core)
add_subdirectory(image)
add_subdirectory(scene)
add_subdirectory(gpu)
add_subdirectory(trace)
add_subdirectory(import)
add_subdirectory(infer)
add_subdirectory(solve)
add_subdirectory(cli)
add_subdirectory(bench)
