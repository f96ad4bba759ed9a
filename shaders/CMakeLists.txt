rayfold_add_shaders(TARGET rayfold_shaders SOURCES
  capture.frag
  capture.vert
  capture_compact.comp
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
  textured_quad.vert)
