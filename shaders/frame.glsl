// Set 0 of every pass: per-frame uniforms.
#include "shared.h"
layout(set = 0, binding = BINDING_FRAME_UBO, std140) uniform FrameBlock {
    FrameUniforms frame;
};
