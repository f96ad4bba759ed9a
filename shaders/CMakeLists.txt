# The constants of shaders/include/*.glsl for the C++ that dispatches these shaders.
rayfold_shader_constants(TARGET rayfold_shader_constants)

rayfold_add_shaders(TARGET rayfold_shaders SOURCES
  object_textured.frag
  object_chart.vert
  object_envmap.frag
  object_envmap.vert
  object_reflector.frag
  object_reflector.vert
  capture_compact.comp
  cube_compose.comp
  dct_inverse.comp
  display_filter.comp
  level_add.comp
  mip_decimate.comp
  texture_compose.comp
  depth_only.frag
  lod_query.frag
  object_id.frag
  primitive_id.frag
  scale_add.comp
  scene_preview.frag
  scene_preview.vert
  solve_combine.comp
  solve_diagonal.comp
  solve_dot.comp
  solve_multiply.comp
  textured_quad.frag
  textured_quad.vert
  chart_coordinates.frag
  triangle_id.frag
  triangle_id.vert)
