// The Null backend: no GL. Runs the rig (so code above the renderer exercises the same
// deformation path) and returns frames of the requested size filled by null_frame_content().
#pragma once

#include <memory>

#include "vagus/renderer.h"

namespace vagus::gl {
CreateResult create_null_renderer(const RendererDesc& desc,
                                  std::shared_ptr<const Character> character);
}
