// Set 0 of every pass: per-frame uniforms.
#ifndef BOUNCE_FRAME_GLSL
#define BOUNCE_FRAME_GLSL
#include "shared.h"
layout(set = 0, binding = BINDING_FRAME_UBO, std140) uniform FrameBlock {
    FrameUniforms frame;
};

// frame_zero(): 0 at run time (frame.technique.w) but unknown to the compiler, as an
// index that keeps a load from being inlined. Lavapipe (Mesa 22.3) inlines uniform-buffer
// and push-constant values that it finds in branch conditions and loop bounds into the
// shader and, while inlining pays, re-inlines and recompiles at every dispatch after they
// changed (its disk cache hides this only while the values repeat). Read with constant
// offsets, the view_proj loads of the indirect passes' visibility march
// (indirect_common.glsl, behind_camera_surface) were inlined: every frame of a moving
// camera recompiled the gather and the fallback, 1.5-2 s each (tests/suite/stress.rs,
// a_moving_camera_compiles_no_new_shader_variants). A dynamic offset is never inlined;
// on a GPU it is one uniform address computation.
int frame_zero() {
    return int(frame.technique.w);
}

// A 32-bit hash: the PCG generator's step and output permutation (the receivers' flux
// samples, the gradient's strata, the history fill's refresh phase).
uint pcg_hash(uint v) {
    uint s = v * 747796405u + 2891336453u;
    uint w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return (w >> 22u) ^ w;
}

mat4 camera_view_proj() {
    int k = frame_zero();
    return mat4(frame.view_proj[k], frame.view_proj[k + 1], frame.view_proj[k + 2],
                frame.view_proj[k + 3]);
}

// The previous frame's view_proj (temporal accumulation), read the same way.
mat4 prev_view_proj() {
    int k = frame_zero();
    return mat4(frame.prev_view_proj[k], frame.prev_view_proj[k + 1],
                frame.prev_view_proj[k + 2], frame.prev_view_proj[k + 3]);
}

// The G-buffer pixel that low-resolution indirect sample q shades: the centre of its
// scale x scale block (the thesis), or with --accumulate an offset within the block that
// moves every frame (frame f: the R2 low-discrepancy sequence, fract(f (1/rho, 1/rho^2) +
// 1/2)), so that frames interpolate from different samples and their average loses the
// blocks. Frame 0 gives fract(1/2) * scale = scale / 2 exactly: the thesis' centre, and
// an image bit-identical to a renderer without accumulation.
//
// GATHER_FRAME is the frame whose offsets and patterns (pattern_rotation, flux_seed in
// indirect_common.glsl) a pass uses: this frame's, except in the temporal gradient, which
// gathers a sample of the previous frame again as that frame did and defines it before
// including this file (indirect_gradient.comp).
#ifndef GATHER_FRAME
#define GATHER_FRAME frame.temporal.x
#endif
// The offset of frame `gather_frame` (lowres_offset: this one's).
ivec2 lowres_offset_of(uint gather_frame, int scale) {
    float f = float(gather_frame & 0xffffu);
    vec2 r = fract(vec2(f * 0.75487767, f * 0.56984029) + 0.5);
    return min(ivec2(floor(r * float(scale))), ivec2(scale - 1));
}
ivec2 lowres_offset(int scale) {
    return lowres_offset_of(GATHER_FRAME, scale);
}

ivec2 lowres_pixel(ivec2 q, int scale, ivec2 size) {
    return min(q * scale + lowres_offset(scale), size - 1);
}

// Pixel p in low-res sample coordinates (sample q sits near q), for the bilinear weights:
// (p + 1/2) / scale - 1/2 for centred samples, shifted with the offset (in integers, so
// that the centred case is the same expression exactly).
vec2 lowres_coord(ivec2 p, int scale) {
    ivec2 pp = p - lowres_offset(scale) + scale / 2;
    return (vec2(pp) + 0.5) / float(scale) - 0.5;
}

// Point light helpers (see LIGHT_POINT in shared.h).
// Screen-space passes return at once on background pixels (frame.switches.z = 1, the
// default). With `--no-background-skip` (0) they do their work on a stand-in surface and
// discard it, so the saving can be measured; the image is the same either way.
// Lavapipe (Mesa 22.3): write the stand-in with selects after a single early return, not
// as assignments inside a nested `if (bg) { if (skip) return; ... }` — that form made
// llvmpipe spend ~65 ms per SSAO dispatch at 96x96 with the shader cache disabled
// (MESA_SHADER_CACHE_DISABLE=true; 1.6 ms with the select form).
bool skip_background() {
    return frame.switches.z != 0u;
}

// The scene's lights (light_layers.y of them, MAX_LIGHTS at most; shared.h). Light li's
// kind, layers and parameters: light_info[li], light_pos[li], ...
// ONE_LIGHT (a stage's `// variant: ONE_LIGHT`, built by build.rs and picked by
// shaders::for_lights for one-light scenes): the constant 1, so the several-lights code
// (gather_lights, pick_light, direct light's loop) folds away before llvmpipe's LLVM sees
// it. With the count read from the frame, lavapipe took 2.2x as long to compile the gathers
// (a 32x32 one-frame render with MESA_SHADER_CACHE_DISABLE=true: 53 s against 24 s).
int light_count() {
#ifdef ONE_LIGHT
    return 1;
#else
    return int(frame.light_layers.y);
#endif
}

bool is_point_light(int li) {
    return frame.light_info[li].x == LIGHT_POINT;
}

bool is_directional_light(int li) {
    return frame.light_info[li].x == LIGHT_DIRECTIONAL;
}

// Light li's first layer in the shadow map / RSM array and its layers.
int light_first_layer(int li) {
    return int(frame.light_info[li].y);
}

// The light whose map `layer` is.
int layer_light(int layer) {
    return int(frame.layer_light[layer >> 2][layer & 3]);
}

// Distance from light li to x along the ray that reaches x: |x - l| for a spot or point
// light; a directional light's distance from the box's near face (light_pos) along
// light_dir. The texel's world size at x is spot_cos.w times light_scale(x).
float light_depth(int li, vec3 x) {
    vec3 d = x - frame.light_pos[li].xyz;
    return is_directional_light(li) ? dot(d, frame.light_dir[li].xyz) : length(d);
}

// What a texel's size at distance 1 (spot_cos[li].w) is multiplied by at x: its distance
// from the light, or 1 for a directional light, whose texels are the same size everywhere.
float light_scale(int li, float dist) {
    return is_directional_light(li) ? 1.0 : dist;
}

// Light li's shadow map / RSM are CUBE_FACES cube faces: a point light, or a spot wider
// than WIDE_SPOT_DEG with --wide-spot cube (whose cone falloff still applies:
// !is_point_light()).
bool light_uses_cube(int li) {
    return frame.light_info[li].z > 1u;
}

// The cube face (0..5 = +X -X +Y -Y +Z -Z) whose frustum contains direction d from the
// light: the axis of d's largest component (ties go to x, then y; d = 0 gives face 0,
// whose projection then has w = 0 — callers guard that).
int cube_face(vec3 d) {
    vec3 a = abs(d);
    if (a.x >= a.y && a.x >= a.z) return d.x >= 0.0 ? 0 : 1;
    if (a.y >= a.z) return d.y >= 0.0 ? 2 : 3;
    return d.z >= 0.0 ? 4 : 5;
}

// Axis of cube face `face` (renderer::CUBE_FACE_AXES).
vec3 cube_face_axis(int face) {
    vec3 axis = vec3(0.0);
    axis[face >> 1] = (face & 1) == 0 ? 1.0 : -1.0;
    return axis;
}
#endif
