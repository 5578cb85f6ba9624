#version 450
#extension GL_GOOGLE_include_directive : require
// Half-resolution SSAO (`--ssao-res half`): the blur and the upsample in one pass. The
// raw half-resolution AO (one value per 2x2 block, estimated at the block's first pixel)
// is blurred over blocks by the 3x3 tent of ssao_blur.comp (box or bilateral, the same
// taps and weights, so the same values as its 2D kernel at scale 2) and brought to full
// resolution, depth-aware: each pixel takes the four nearest blurred blocks with bilinear
// weights times the bilateral blur's surface weight (ssao_surface_weight), so AO does not
// bleed across silhouettes.
//
// Edge refinement (pc.refine_below > 0): a pixel with fewer than refine_below of its four
// blocks on its own surface (surface weight > 1/2) sits at a crease or a silhouette, where
// the blocks it can use lie farther from the edge than it does: interpolating them
// brightens contact shadows. Such a pixel estimates its AO itself instead, with the
// SSAO kernel at each of the four rotations of the half-resolution noise period (4x the
// samples, the rotations its tent blur would have averaged), unblurred. About 6 % of the
// default view's geometry pixels (the room's creases, the box bases). The work is packed
// per workgroup: the pixels to refine are listed in shared memory and every invocation
// of the group then takes one (pixel, rotation) pair of the list, so a few edge pixels
// do not hold a whole SIMD row (or warp) for 4x the samples while the others idle.
// Without refinement, a pixel none of whose four blocks is on its surface (a sliver thinner
// than a block) takes its own block's value.
// Tiled as ssao_blur_tiled.comp: a 16x16 workgroup first loads the 11x11 blocks whose raw
// AO its blur needs (AO, position, normal, geometry or not) into shared memory, blurs the
// 9x9 blocks its pixels interpolate from there, and interpolates from those: 0.5 loads per
// pixel instead of 4 (and no half-resolution image written and read again).
#include "frame.glsl"
#include "ssao_common.glsl"
#define GROUP 16
#define BLOCKS (GROUP / 2 + 1)
#define RAW (BLOCKS + 2)
layout(local_size_x = GROUP, local_size_y = GROUP) in;
layout(set = 1, binding = BINDING_BLUR_IN) uniform sampler2D ao_raw;
layout(set = 1, binding = BINDING_BLUR_DEPTH) uniform sampler2D depth_tex;
layout(set = 1, binding = BINDING_BLUR_NORMAL) uniform sampler2D normal_tex;
layout(set = 1, binding = BINDING_BLUR_OUT, r32f) uniform writeonly image2D ao_out;
layout(set = 1, binding = BINDING_BLUR_NOISE) uniform sampler2D noise_tex;
layout(set = 1, binding = BINDING_BLUR_KERNEL, std140) uniform Kernel {
    vec4 kernel[MAX_SSAO_SAMPLES];
};
#include "ssao_estimate.glsl"
layout(push_constant) uniform Params {
    float radius;
    uint mode;
    float plane_tolerance; // fraction of the radius
    int scale;             // 2
    ivec2 step;
    float bias;            // the SSAO estimator's (fraction of the radius)
    uint samples;          // the SSAO kernel's size
    float normal_sin;
    uint refine_below;     // 0: no refinement
} pc;

// The blocks the blur reads (from the group's first block - 1 on): xyz their position,
// w their raw AO; and their normal, w 1 for geometry, 0 for background.
shared vec4 raw_pos_ao[RAW * RAW];
shared vec4 raw_normal[RAW * RAW];
// The blurred AO of the blocks the pixels interpolate from (the group's first block on).
shared float block_ao[BLOCKS * BLOCKS];
// The group's pixels to refine (local invocation indices) and, per (pixel, rotation)
// pair, the rotation's summed occlusion.
shared uint refine_count;
shared uint refine_pixel[GROUP * GROUP];
shared float refine_occlusion[GROUP * GROUP * 4];

// The pixel's position and normal (the stand-in surface for background in measurement
// mode, --no-background-skip); `bg`: background.
void surface(ivec2 p, out vec3 x, out vec3 n, out bool bg) {
    vec4 nc = texelFetch(normal_tex, p, 0);
    float dc = texelFetch(depth_tex, p, 0).r;
    bg = nc.w < 0.5 || dc <= 0.0;
    dc = bg ? 0.5 : dc;
    n = bg ? vec3(0.0, 0.0, 1.0) : nc.xyz;
    x = reconstruct(p, dc);
}

void main() {
    ivec2 size = ivec2(frame.screen.xy);
    ivec2 hsize = (size + pc.scale - 1) / pc.scale; // the blocks' grid
    ssao_setup_reconstruct();
    if (gl_LocalInvocationIndex == 0u) refine_count = 0u;
    // Load: raw slot r is block clamp(origin - 1 + r), as ssao_blur.comp clamps its taps
    // to the grid; BLOCKS = 9 cover floor(p / 2) + {0, 1} of the group's 16 pixels, and
    // the blur of those reaches one block further on each side.
    ivec2 origin = ivec2(gl_WorkGroupID.xy) * (GROUP / 2);
    for (uint i = gl_LocalInvocationIndex; i < uint(RAW * RAW); i += uint(GROUP * GROUP)) {
        ivec2 h = clamp(origin - 1 + ivec2(int(i) % RAW, int(i) / RAW), ivec2(0), hsize - 1);
        ivec2 q = min(h * pc.scale, size - 1);
        vec4 nq = texelFetch(normal_tex, q, 0);
        float dq = texelFetch(depth_tex, q, 0).r;
        bool geometry = !(nq.w < 0.5 || dq <= 0.0);
        vec3 xq = geometry ? reconstruct(q, dq) : vec3(0.0);
        raw_pos_ao[i] = vec4(xq, texelFetch(ao_raw, q, 0).r);
        raw_normal[i] = vec4(nq.xyz, geometry ? 1.0 : 0.0);
    }
    barrier();
    // Blur: block slot b is block hb = clamp(origin + b); its taps clamp(hb + o) lie in
    // raw slots clamp(hb + o) - (origin - 1), within 0..RAW-1 (origin < hsize).
    float inv_tol = 1.0 / (pc.plane_tolerance * pc.radius);
    bool bilateral = pc.mode == BLUR_BILATERAL;
    int n_taps = ssao_blur_taps(pc.scale);
    for (uint i = gl_LocalInvocationIndex; i < uint(BLOCKS * BLOCKS); i += uint(GROUP * GROUP)) {
        ivec2 hb = clamp(origin + ivec2(int(i) % BLOCKS, int(i) / BLOCKS), ivec2(0), hsize - 1);
        ivec2 rc = hb - (origin - 1);
        vec4 cn = raw_normal[rc.y * RAW + rc.x];
        // A background block's blurred value is 1 in either background mode (ssao_blur.comp).
        if (cn.w < 0.5) {
            block_ao[i] = 1.0;
            continue;
        }
        vec3 cx = raw_pos_ao[rc.y * RAW + rc.x].xyz;
        float sum = 0.0;
        float wsum = 0.0;
        for (int k = 0; k < n_taps * n_taps; ++k) {
            ivec2 ti = ivec2(k % n_taps, k / n_taps);
            ivec2 o = ivec2(ssao_blur_offset(pc.scale, ti.x), ssao_blur_offset(pc.scale, ti.y));
            float w = ssao_blur_weight(pc.scale, ti.x) * ssao_blur_weight(pc.scale, ti.y);
            ivec2 r = clamp(hb + o, ivec2(0), hsize - 1) - (origin - 1);
            int j = r.y * RAW + r.x;
            vec4 pa = raw_pos_ao[j];
            if (bilateral) {
                vec4 nq = raw_normal[j];
                if (nq.w < 0.5) continue;
                w *= ssao_surface_weight(cn.xyz, cx, nq.xyz, pa.xyz, inv_tol);
            }
            sum += pa.w * w;
            wsum += w;
        }
        block_ao[i] = sum / max(wsum, 1e-6);
    }
    barrier();
    // Every invocation reaches the barriers below (no early return): a pixel outside the
    // image or stored already just has nothing left to do.
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    bool inside = all(lessThan(p, size));
    vec3 xc, nc;
    bool bg;
    surface(min(p, size - 1), xc, nc, bg);
    bool refine = false;
    uint slot = 0u;
    if (inside && bg && skip_background()) {
        imageStore(ao_out, p, vec4(1.0));
    } else if (inside) {
        // Block centres sit at the blocks' first pixels: block h estimates pixel scale * h.
        vec2 f = vec2(p) / float(pc.scale);
        ivec2 i0 = ivec2(floor(f));
        vec2 t = f - vec2(i0);
        float sum = 0.0;
        float wsum = 0.0;
        uint on_surface = 0u;
        for (int k = 0; k < 4; ++k) {
            ivec2 o = ivec2(k & 1, k >> 1);
            // Block slot l is clamp(origin + l) = clamp(i0 + o, 0, hsize - 1); its
            // position and normal are those of raw slot clamp(i0 + o) - (origin - 1).
            ivec2 l = i0 + o - origin;
            ivec2 r = clamp(i0 + o, ivec2(0), hsize - 1) - (origin - 1);
            vec4 nq = raw_normal[r.y * RAW + r.x];
            if (nq.w < 0.5) continue;
            vec3 xq = raw_pos_ao[r.y * RAW + r.x].xyz;
            float s = ssao_surface_weight(nc, xc, nq.xyz, xq, inv_tol);
            on_surface += s > 0.5 ? 1u : 0u;
            float bil = (o.x == 1 ? t.x : 1.0 - t.x) * (o.y == 1 ? t.y : 1.0 - t.y);
            float w = bil * s;
            sum += w * block_ao[l.y * BLOCKS + l.x];
            wsum += w;
        }
        refine = !bg && on_surface < pc.refine_below;
        if (refine) {
            slot = atomicAdd(refine_count, 1u);
            refine_pixel[slot] = gl_LocalInvocationIndex;
        } else {
            // Guard: no block on this surface (or weights underflowing): the own block's
            // value.
            ivec2 own_slot = min(p / pc.scale, hsize - 1) - origin;
            float own = block_ao[own_slot.y * BLOCKS + own_slot.x];
            imageStore(ao_out, p, vec4(bg ? 1.0 : (wsum > 1e-6 ? sum / wsum : own)));
        }
    }
    barrier();
    // The packed refinement: (pixel, rotation) pair w of the list.
    int period = ssao_noise_period(pc.scale);
    uint rotations = uint(period * period); // 4
    uint count = min(pc.samples, uint(MAX_SSAO_SAMPLES));
    for (uint w = gl_LocalInvocationIndex; w < refine_count * rotations; w += uint(GROUP * GROUP)) {
        uint l = refine_pixel[w / rotations];
        ivec2 q = ivec2(gl_WorkGroupID.xy) * GROUP + ivec2(l % uint(GROUP), l / uint(GROUP));
        vec3 x, n;
        bool qbg;
        surface(q, x, n, qbg);
        int j = int(w % rotations);
        vec2 rot = texelFetch(noise_tex, ivec2(j % period, j / period), 0).xy;
        refine_occlusion[w] = ssao_occlusion(x, normalize(n), rot, pc.radius, pc.bias,
                                             pc.normal_sin, count);
    }
    barrier();
    if (refine) {
        float occlusion = 0.0;
        for (uint j = 0u; j < rotations; ++j) occlusion += refine_occlusion[slot * rotations + j];
        float ao = 1.0 - occlusion / float(max(count, 1u) * rotations);
        imageStore(ao_out, p, vec4(clamp(ao, 0.0, 1.0)));
    }
}
