#version 450
#extension GL_GOOGLE_include_directive : require
// Turns the fallback pixel count into the indirect dispatch's group count (0 groups when
// every pixel interpolated: the fallback then does no work at all).
#include "shared.h"
layout(local_size_x = 1) in;
layout(set = 1, binding = BINDING_IND_COUNTERS, std430) readonly buffer Counters {
    uint fallback_count;
    uint fallback_invocations;
};
layout(set = 1, binding = BINDING_IND_ARGS, std430) writeonly buffer Args { uint args[3]; };
void main() {
    args[0] = (fallback_count + uint(FALLBACK_GROUP) - 1u) / uint(FALLBACK_GROUP);
    args[1] = 1u;
    args[2] = 1u;
}
