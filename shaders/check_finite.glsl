// BOUNCE_CHECK_FINITE: count the texels of one intermediate buffer that hold NaN or Inf.
// Included by check_finite.comp (2D images) and check_finite_array.comp (layered images).
#include "shared.h"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 1, std430) buffer Counts { uint counts[MAX_CHECKED_BUFFERS]; };
layout(push_constant) uniform Params { uint slot; } pc;

void check(vec4 v) {
    if (any(isnan(v)) || any(isinf(v))) atomicAdd(counts[pc.slot], 1u);
}
