#version 450
#extension GL_GOOGLE_include_directive : require
// Flux importance sampling over the whole RSM (beyond the thesis;
// --flux-samples M), stage 2 of 2: FLUX_VPLS texels drawn in proportion to their weight
// in the pyramid of flux_pyramid.comp by hierarchical sample warping (Clarberg et al.
// 2005): a 2D Sobol point picks the layer with its first coordinate, then descends the
// pyramid, at each level choosing the left or right column of the four children with u
// and the upper or lower child of that column with v, each time rescaling the coordinate
// to [0, 1). The warp keeps the set's stratification, so an aligned block of the list (a
// receiver's, indirect_common.glsl) is spread over the flux as well. Every frame of
// --accumulate shifts the set (R2), so frames draw different texels.
#include "flux_pyramid.glsl"
layout(local_size_x = FLUX_GROUP) in;

// Picks child 0 (weight a) or 1 (weight b) with u and rescales u to [0, 1) within the
// choice. Guard: a + b = 0 (only at a zero parent, never reached: the descent enters only
// nodes of positive weight, see draw) picks 0; the rescaled u is kept below 1, as
// rounding can land it on 1.
uint choose(float a, float b, inout float u) {
    float t = a + b;
    float p = t > 0.0 ? a / t : 1.0;
    uint k;
    if (u < p) {
        u = u / p;
        k = 0u;
    } else {
        u = (u - p) / (1.0 - p);
        k = 1u;
    }
    u = min(u, 0.99999994);
    return k;
}

// The first two dimensions of the Sobol sequence, a (0, 2)-sequence in base 2: every
// aligned block of 2^m consecutive points is a (0, m, 2)-net (one point in each of the
// 2^m equal rectangles of any shape), so a receiver's block of the list is stratified
// (indirect_common.glsl, flux_texel). Dimension 0 is the radical inverse; dimension 1's
// direction numbers are v_j = v_{j-1} ^ (v_{j-1} >> 1), v_0 = 2^31.
vec2 sobol(uint i) {
    uint r = 0u;
    uint v = 1u << 31;
    for (uint k = i; k != 0u; k >>= 1, v ^= v >> 1)
        if ((k & 1u) != 0u) r ^= v;
    return vec2(bitfieldReverse(i), r) * 2.3283064365386963e-10;
}

void draw(uint k) {
    uint layers = frame.light_layers.x;
    uint top = levels[0].w;
    float total = 0.0;
    for (uint z = 0u; z < layers; ++z) total += node(top, ivec2(0), z);
    if (k == 0u) {
        vpl_header[0] = floatBitsToUint(total);
        vpl_header[1] = uint(FLUX_VPLS);
        vpl_header[2] = 0u;
        vpl_header[3] = 0u;
        // Each light's total over its layers (several lights: the gather's light
        // selection, indirect_common.glsl pick_light); 0 for the slots of no light.
        for (uint li = 0u; li < uint(MAX_LIGHTS); ++li) {
            float t = 0.0;
            if (li < frame.light_layers.y) {
                uint first = frame.light_info[li].y;
                for (uint z = first; z < first + frame.light_info[li].z; ++z)
                    t += node(top, ivec2(0), z);
            }
            vpl_header[4u + li] = floatBitsToUint(t);
        }
    }
    // Guard: no flux anywhere (a light that sees nothing): the gather reads total = 0 and
    // takes no flux samples; the list is left as it is.
    if (!(total > 0.0)) return;
    // The point: Sobol point k, shifted per --accumulate frame by the R2 sequence (f = 0
    // shifts by 0; f wraps at 2^16 so float(f) * c keeps its fraction's precision), kept
    // below 1.
    float f = float(frame.temporal.x & 0xffffu);
    vec2 p = sobol(k);
    float u = min(fract(p.x + f * 0.75487767), 0.99999994);
    float v = min(fract(p.y + f * 0.56984029), 0.99999994);
    // The layer: u along the layers' cumulative weights.
    uint layer = 0u;
    float acc = 0.0;
    float target = u * total;
    for (uint z = 0u; z < layers; ++z) {
        float w = node(top, ivec2(0), z);
        layer = z;
        if (w > 0.0 && target < acc + w) {
            u = clamp((target - acc) / w, 0.0, 0.99999994);
            break;
        }
        acc += w;
    }
    // The descent: at each level the four children of node c.
    ivec2 c = ivec2(0);
    for (uint l = top; l > 0u; --l) {
        ivec2 b = 2 * c;
        uint m = l - 1u;
        float c00 = node(m, b, layer), c10 = node(m, b + ivec2(1, 0), layer);
        float c01 = node(m, b + ivec2(0, 1), layer), c11 = node(m, b + ivec2(1, 1), layer);
        uint x = choose(c00 + c01, c10 + c11, u);
        uint y = x == 0u ? choose(c00, c01, v) : choose(c10, c11, v);
        c = b + ivec2(x, y);
    }
    vpl[k] = uint(c.x) | (uint(c.y) << 12) | (layer << 24);
}

void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k < uint(FLUX_VPLS)) draw(k);
}
