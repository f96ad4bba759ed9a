#include "engine/codec/content.h"

namespace rayfold::codec {

const char* to_string(Layer layer) { return layer == Layer::Diffuse ? "diffuse" : "specular"; }

}  // namespace rayfold::codec
