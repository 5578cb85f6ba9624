#version 450
#extension GL_GOOGLE_include_directive : require
// SSAO blur, tiled (`--ssao-blur-kernel tiled`): the 2D kernel of ssao_blur.comp
// (pc.step = (0, 0)) with the same taps, weights and summation order, so the same result;
// only where the taps come from differs. A 16x16 workgroup first loads the 19x19 pixels
// its footprints cover (offsets -2..1 around each of its pixels; the half-resolution
// tent's -1..1 fits inside) into shared memory: AO, the reconstructed position, the normal
// and whether the pixel is geometry. Each pixel then reads its taps from there: per pixel
// about 1.4 loads of each input instead of one per tap, and 1.4 position reconstructions.
// Half resolution (pc.scale = 2) would work on the blocks' first pixels, as in
// ssao_blur.comp; the renderer runs the tent at half resolution with ssao_blur.comp.
// On lavapipe this pass is no faster than ssao_blur.comp's 2D kernel: there, a shader
// with a barrier runs its invocations as coroutines (ssao_upsample.comp has the figures).
#include "frame.glsl"
#include "ssao_common.glsl"
#define GROUP 16
#define APRON_LO 2
#define APRON_HI 1
#define TILE (GROUP + APRON_LO + APRON_HI)
layout(local_size_x = GROUP, local_size_y = GROUP) in;
layout(set = 1, binding = BINDING_BLUR_IN) uniform sampler2D ao_in;
layout(set = 1, binding = BINDING_BLUR_DEPTH) uniform sampler2D depth_tex;
layout(set = 1, binding = BINDING_BLUR_NORMAL) uniform sampler2D normal_tex;
layout(set = 1, binding = BINDING_BLUR_OUT, r32f) uniform writeonly image2D ao_out;
layout(push_constant) uniform Params {
    float radius;
    uint mode;
    float plane_tolerance; // fraction of the radius
    int scale;             // 2 (`--ssao-res half`): blur the half-resolution estimate
    ivec2 step;            // unused: always the 2D kernel
    float bias;            // unused (ssao_upsample.comp's refinement)
    uint samples;
    float normal_sin;
    uint refine_below;
} pc;

// xyz: reconstructed position, w: AO.
shared vec4 tile_pos_ao[TILE * TILE];
// xyz: normal, w: 1 for geometry, 0 for background.
shared vec4 tile_normal[TILE * TILE];

void main() {
    ivec2 out_size = imageSize(ao_out);
    ivec2 size = ivec2(frame.screen.xy);
    ssao_setup_reconstruct();
    // Load: tile pixel t is grid pixel origin + t, clamped to the grid as ssao_blur.comp
    // clamps its taps.
    ivec2 origin = ivec2(gl_WorkGroupID.xy) * GROUP - APRON_LO;
    for (uint i = gl_LocalInvocationIndex; i < uint(TILE * TILE); i += uint(GROUP * GROUP)) {
        ivec2 t = ivec2(int(i) % TILE, int(i) / TILE);
        ivec2 qh = clamp(origin + t, ivec2(0), out_size - 1);
        ivec2 q = min(qh * pc.scale, size - 1); // G-buffer pixel
        float ao = texelFetch(ao_in, q, 0).r;
        vec4 nq = texelFetch(normal_tex, q, 0);
        float dq = texelFetch(depth_tex, q, 0).r;
        bool geometry = !(nq.w < 0.5 || dq <= 0.0);
        // Background pixels never contribute to the bilateral blur; their position is
        // not needed (and the box blur reads only AO).
        vec3 xq = geometry ? reconstruct(q, dq) : vec3(0.0);
        tile_pos_ao[i] = vec4(xq, ao);
        tile_normal[i] = vec4(nq.xyz, geometry ? 1.0 : 0.0);
    }
    barrier();
    ivec2 ph = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(ph, out_size))) return;
    ivec2 p = ph * pc.scale; // G-buffer pixel
    vec4 nc = texelFetch(normal_tex, p, 0);
    float dc = texelFetch(depth_tex, p, 0).r;
    bool bg = nc.w < 0.5 || dc <= 0.0;
    if (bg && skip_background()) {
        imageStore(ao_out, ph, vec4(1.0));
        return;
    }
    // Measurement mode (--no-background-skip): a stand-in surface, result discarded below.
    dc = bg ? 0.5 : dc;
    nc = bg ? vec4(0.0, 0.0, 1.0, 1.0) : nc;
    vec3 xc = reconstruct(p, dc);
    bool bilateral = pc.mode == BLUR_BILATERAL;
    float inv_tol = 1.0 / (pc.plane_tolerance * pc.radius);
    ivec2 lc = ivec2(gl_LocalInvocationID.xy) + APRON_LO;
    int n = ssao_blur_taps(pc.scale);
    float sum = 0.0;
    float wsum = 0.0;
    for (int k = 0; k < n * n; ++k) {
        ivec2 i = ivec2(k % n, k / n);
        ivec2 o = ivec2(ssao_blur_offset(pc.scale, i.x), ssao_blur_offset(pc.scale, i.y));
        float w = ssao_blur_weight(pc.scale, i.x) * ssao_blur_weight(pc.scale, i.y);
        int j = (lc.y + o.y) * TILE + lc.x + o.x;
        vec4 pa = tile_pos_ao[j];
        if (bilateral) {
            vec4 nq = tile_normal[j];
            if (nq.w < 0.5) continue;
            w *= ssao_surface_weight(nc.xyz, xc, nq.xyz, pa.xyz, inv_tol);
        }
        sum += pa.w * w;
        wsum += w;
    }
    // The centre pixel always has weight >= 1 in both modes, so wsum >= 1 for geometry.
    imageStore(ao_out, ph, vec4(bg ? 1.0 : sum / max(wsum, 1e-6)));
}
