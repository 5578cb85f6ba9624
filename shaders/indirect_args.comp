#version 450
#extension GL_GOOGLE_include_directive : require
// Turns the fallback's counts into indirect dispatches' group counts (0 groups when there
// is nothing to do: that dispatch then does no work at all). Stage 0 (`--fallback
// gather`): the full gather over the interpolation's failed pixels. Hierarchical fallback
// (indirect_hier.glsl): stage 1 = level 0's block gathers and the resolve of the failed
// pixels; stage 2 = level 1's block gathers and resolve; stage 3 = the full gather of what
// is left.
#include "frame.glsl"
#include "indirect_hier.glsl"
layout(local_size_x = 1) in;
layout(set = 1, binding = BINDING_IND_COUNTERS, std430) readonly buffer Counters {
    uint fallback_count;
    uint fallback_invocations;
};
layout(set = 1, binding = BINDING_IND_ARGS, std430) writeonly buffer Args { uint args[3]; };
layout(push_constant) uniform Params {
    uint stage;
} pc;

uint groups(uint n) { return (n + uint(FALLBACK_GROUP) - 1u) / uint(FALLBACK_GROUP); }

void set_args(uint at, uint n) {
    hier[at] = groups(n);
    hier[at + 1u] = 1u;
    hier[at + 2u] = 1u;
}

void main() {
    if (pc.stage == 0u) {
        args[0] = groups(fallback_count);
        args[1] = 1u;
        args[2] = 1u;
    } else if (pc.stage == 1u) {
        set_args(HA_BLOCKS0, hier[HC_BLOCKS0]);
        set_args(HA_RESOLVE0, fallback_count);
    } else if (pc.stage == 2u) {
        set_args(HA_BLOCKS1, hier[HC_BLOCKS1]);
        set_args(HA_RESOLVE1, hier[HC_LIST1]);
    } else {
        set_args(HA_GATHER, hier[HC_LIST2]);
    }
}
