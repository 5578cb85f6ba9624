#version 450
#extension GL_GOOGLE_include_directive : require
// Hierarchical fallback (indirect_hier.glsl): every pixel still to serve at `level`
// (level 0: the interpolation's failed pixels; level 1: those level 0 could not serve)
// interpolates from the gathered blocks of the 3x3 blocks around its own (at 1x1 blocks:
// the gathers at the 3x3 pixels around it, its own always among them), keeping those
// whose gathered pixel is near (within `interp.x` of this level's spacings) and whose normal
// is similar, as the 1/8 interpolation does; tent weights over the distance in blocks
// (2 - |d| per axis, |d| < 2). A pixel's own block always has a sample (it or another
// failed pixel claimed it), but possibly of another surface; what no block serves goes to
// level 1 (claiming its 2x2 block) or, after level 1, to the full gather.
#include "frame.glsl"
#include "indirect_hier.glsl"
layout(local_size_x = FALLBACK_GROUP) in;
layout(set = 1, binding = BINDING_IND_GPOS) uniform sampler2D g_position;
layout(set = 1, binding = BINDING_IND_GNORMAL) uniform sampler2D g_normal;
layout(set = 1, binding = BINDING_IND_OUT, rgba32f) uniform writeonly image2D out_e;
layout(set = 1, binding = BINDING_IND_LIST, std430) readonly buffer List { uint list[]; };
layout(set = 1, binding = BINDING_IND_COUNTERS, std430) buffer Counters {
    uint fallback_count;
    uint fallback_invocations;
};
layout(push_constant) uniform Params {
    int level;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint count = pc.level == 0 ? fallback_count : hier[HC_LIST1];
    if (i >= count) return;
    ivec2 p = pixel_of(pc.level == 0 ? list[i] : hier[hier_pixel_list(1) + i]);
    vec3 x = texelFetch(g_position, p, 0).xyz;
    vec3 n = texelFetch(g_normal, p, 0).xyz;
    int b = hier_block(pc.level);
    ivec2 nb = ivec2(hier_blocks(pc.level));
    ivec2 c = p / b;
    // This level's spacing at the pixel, as in indirect_interpolate.comp.
    float max_dist = frame.interp.x * float(b) * frame.interp.z * distance(x, frame.camera_pos.xyz);
    uint table = hier_table(pc.level);
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    for (int k = 0; k < 9; ++k) {
        ivec2 q = c + ivec2(k % 3, k / 3) - 1;
        if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, nb))) continue;
        uint at = table + 4u * (uint(q.y) * uint(nb.x) + uint(q.x));
        uint claim = hier[at];
        if (claim == HIER_UNCLAIMED) continue;
        ivec2 sp = pixel_of(claim);
        vec3 xs = texelFetch(g_position, sp, 0).xyz;
        vec3 ns = texelFetch(g_normal, sp, 0).xyz;
        if (distance(xs, x) > max_dist || dot(ns, n) < frame.interp.y) continue;
        // |sp - p| < 2b per axis (sp lies in a neighbouring block), so d < 2; the weight is
        // kept strictly positive so an accepted sample always counts.
        vec2 d = abs(vec2(sp - p)) / float(b);
        float w = max((2.0 - d.x) * (2.0 - d.y), 1e-4);
        sum += w * vec3(uintBitsToFloat(hier[at + 1u]), uintBitsToFloat(hier[at + 2u]),
                        uintBitsToFloat(hier[at + 3u]));
        wsum += w;
    }
    if (wsum > 0.0) {
        imageStore(out_e, p, vec4(sum / wsum, 1.0));
    } else if (pc.level == 0) {
        hier_claim(1, p);
        hier_append(1, p);
    } else {
        hier_append(2, p);
    }
}
