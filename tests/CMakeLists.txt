include(GoogleTest)
find_package(GTest REQUIRED)

# rayfold_add_test(NAME SOURCES a.cpp ... [LABELS vulkan e2e] [LIBS extra] [BARE])
# Each test case becomes its own ctest entry carrying the labels (unit tests get 'unit').
# BARE tests link only LIBS (not the whole engine, no shaders), so a sanitizer build of them
# compiles just what they test.
function(rayfold_add_test name)
  cmake_parse_arguments(ARG "BARE" "" "SOURCES;LABELS;LIBS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  if(ARG_BARE)
    target_link_libraries(${name} PRIVATE rayfold_test_support GTest::gtest ${ARG_LIBS})
  else()
    target_link_libraries(${name} PRIVATE rayfold_engine rayfold_test_support GTest::gtest ${ARG_LIBS})
    add_dependencies(${name} rayfold_shaders)
  endif()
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
add_subdirectory(chart)
add_subdirectory(solve)
add_subdirectory(codec)
add_subdirectory(cli)
add_subdirectory(bench)
add_subdirectory(player)
