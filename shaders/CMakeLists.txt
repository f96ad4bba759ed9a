rayfold_add_shaders(TARGET rayfold_shaders SOURCES
  lod_query.frag
  object_id.frag
  primitive_id.frag
  scale_add.comp
  scene_preview.frag
  scene_preview.vert
  textured_quad.frag
  textured_quad.vert)
