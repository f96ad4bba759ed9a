# rayfold_add_shaders(TARGET name SOURCES a.comp b.frag ...)
# Compiles each GLSL file to ${RAYFOLD_SHADER_OUTPUT_DIR}/<file>.spv with glslangValidator;
# the engine's ShaderRegistry loads them by that name at run time. Shaders include the layouts
# they share with C++ from shaders/include/ (#include "name.glsl"); glslangValidator's depfile
# lists the files each one included, so editing an include rebuilds exactly its shaders.
function(rayfold_add_shaders)
  cmake_parse_arguments(ARG "" "TARGET" "SOURCES" ${ARGN})
  set(outputs)
  foreach(src IN LISTS ARG_SOURCES)
    get_filename_component(name ${src} NAME)
    set(out ${RAYFOLD_SHADER_OUTPUT_DIR}/${name}.spv)
    set(depfile ${CMAKE_CURRENT_BINARY_DIR}/${name}.d)
    add_custom_command(
      OUTPUT ${out}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${RAYFOLD_SHADER_OUTPUT_DIR}
      COMMAND Vulkan::glslangValidator --target-env vulkan1.3 -g0
              -I${PROJECT_SOURCE_DIR}/shaders/include --depfile ${depfile}
              -o ${out} ${CMAKE_CURRENT_SOURCE_DIR}/${src}
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${src}
      DEPFILE ${depfile}
      COMMENT "GLSL ${name}"
      VERBATIM)
    list(APPEND outputs ${out})
  endforeach()
  add_custom_target(${ARG_TARGET} ALL DEPENDS ${outputs})
endfunction()
