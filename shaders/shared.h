// Constants and struct layouts shared by the host (build.rs turns every `#define NAME number`
// into a Rust const in bounce::shared) and the GLSL passes. Keep values plain numbers.
#ifndef BOUNCE_SHARED_H
#define BOUNCE_SHARED_H

// Descriptor set 0: per-frame data, used by every pass.
#define BINDING_FRAME_UBO 0
// Descriptor set 1 (G-buffer pass): the material's diffuse texture.
#define BINDING_ALBEDO_TEXTURE 0
// Descriptor set 1 (direct-light subpass): G-buffer input attachments.
#define BINDING_IN_NORMAL 0
#define BINDING_IN_ALBEDO 1
#define BINDING_IN_POSITION 2
#define BINDING_IN_LIGHTPOS 3
#define BINDING_SHADOW_MAP 4
// Descriptor set 1 (composite pass).
#define BINDING_DIRECT 0
#define BINDING_COMPOSITE_ALBEDO 1
#define BINDING_COMPOSITE_AO 2
#define BINDING_COMPOSITE_AO_RAW 3
#define BINDING_COMPOSITE_NORMAL 4
#define BINDING_COMPOSITE_POSITION 5
// Descriptor set 1 (SSAO, thesis 3.1).
#define BINDING_SSAO_DEPTH 0
#define BINDING_SSAO_NORMAL 1
#define BINDING_SSAO_NOISE 2
#define BINDING_SSAO_KERNEL 3
#define BINDING_SSAO_OUT 4
// Descriptor set 1 (SSAO blur).
#define BINDING_BLUR_IN 0
#define BINDING_BLUR_DEPTH 1
#define BINDING_BLUR_NORMAL 2
#define BINDING_BLUR_OUT 3
#define BINDING_BLUR_NOISE 4
#define BINDING_BLUR_KERNEL 5

// Descriptor set 1 (indirect light, thesis 3.3-3.4): inputs shared by every indirect pass.
#define BINDING_IND_GPOS 0
#define BINDING_IND_GNORMAL 1
#define BINDING_IND_RSM_POS 2
#define BINDING_IND_RSM_NORMAL 3
#define BINDING_IND_RSM_FLUX 4
#define BINDING_IND_PATTERN 5
#define BINDING_IND_LOWRES 6
#define BINDING_IND_OUT 7
#define BINDING_IND_LIST 8
#define BINDING_IND_COUNTERS 9
#define BINDING_IND_ARGS 10
// Composite: indirect inputs and RSM views.
#define BINDING_COMPOSITE_INDIRECT 6
#define BINDING_COMPOSITE_LOWRES 7
#define BINDING_COMPOSITE_RSM_POS 8
#define BINDING_COMPOSITE_RSM_NORMAL 9
#define BINDING_COMPOSITE_RSM_FLUX 10

// BOUNCE_CHECK_FINITE: most buffers checked per frame.
#define MAX_CHECKED_BUFFERS 32

// Indirect light: most RSM samples per pixel, the fallback workgroup size.
#define MAX_RSM_SAMPLES 1024
#define FALLBACK_GROUP 64
// Most visibility march steps per pixel light (indirect_common.glsl, vpl_visibility).
#define MAX_VISIBILITY_STEPS 16
// Most visibility tests per receiver with --visibility-samples (indirect_resample.glsl).
#define MAX_VISIBILITY_SAMPLES 8
// --reservoir-history H (indirect_resample.glsl): at most this many frames of candidates
// per kept reservoir, and the largest RSM whose texels a kept reservoir can name (13 bits
// per coordinate, 6 bits of layer: RESERVOIR_NONE is no texel).
#define MAX_RESERVOIR_HISTORY 64
#define RESERVOIR_MAX_RSM_SIZE 8192
#define RESERVOIR_NONE 0xffffffffu
// Visibility tests (FrameUniforms.modes.w; bounce::passes::indirect::Visibility).
#define VISIBILITY_RSM 1
#define VISIBILITY_RSM_CAMERA 2
// Low-resolution joint bilateral denoise (indirect_denoise.comp): radius and spatial
// Gaussian sigma in low-res samples. Measured on the default scene at 256², RSM 256, 200
// samples, indirect rel RMSE against the ground truth: no denoise 14.8 %; radius 1 with
// sigma 0.5 / 0.67 / 0.8 / 1.0: 13.3 / 13.2 / 13.5 / 14.0 %; radius 2 with sigma 0.8 / 1.0
// / 1.33: 13.7 / 14.6 / 16.1 % (wider filters blur the indirect shadows away).
#define DENOISE_RADIUS 1
#define DENOISE_SIGMA 0.67
// Hierarchical fallback (indirect_hier.glsl): the storage buffer's header of counters
// (blocks claimed per level, pixels left for level 1 and for the full gather, full-gather
// invocations) and indirect-dispatch argument triples (block gathers and resolves per
// level, then the full gather), in uints.
#define BINDING_IND_HIER 11
#define HIER_HEADER 24
// A block table's claim word before any pixel claimed the block (indirect_hier.glsl).
#define HIER_UNCLAIMED 0xffffffffu
// Block sizes (pixels) of the two levels. Level 1 at 1x1 gathers every pixel level 0
// left at the pixel itself, and its resolve averages those gathers over the 3x3 pixels of
// the same surface; so no pixel reaches the full gather. Measured at 256² on six scenes
// against the ground truth (docs/results.md, run E): 4x4 / 2x2 blocks
// gathered at 16 % of the failed pixels and were up to 0.5 points of indirect RMSE worse
// than the full gather; 2x2 / 1x1 gather at about half of them and are 0.2-3.1 points
// better on all six (the full gather with each pixel's own rotation), FLIP within 0.0002.
#define HIER_BLOCK0 2
#define HIER_BLOCK1 1
#define HC_BLOCKS0 0
#define HC_BLOCKS1 1
#define HC_LIST1 2
#define HC_LIST2 3
#define HA_BLOCKS0 8
#define HA_RESOLVE0 11
#define HA_BLOCKS1 14
#define HA_RESOLVE1 17
#define HA_GATHER 20
// Fallback modes (push constants of indirect_interpolate/args/fallback.comp).
#define FALLBACK_MODE_GATHER 0
#define FALLBACK_MODE_HIER 1
// Temporal accumulation of the indirect irradiance (indirect_temporal.comp, --accumulate
// N; beyond the thesis): bindings of its set, the most frames averaged,
// and the history rejection. A pixel's history is the previous frame's pixel its world
// position projects to; it is used only if that pixel saw the same surface: its stored
// position lies within TEMPORAL_PLANE_TOL pixel footprints of this pixel's tangent plane
// and within TEMPORAL_DIST_TOL footprints of the point, and the normals agree to
// TEMPORAL_NORMAL_COS (25 degrees, as the interpolation's default). A static camera
// reprojects every pixel onto itself (distance 0); a moving one lands within about one
// footprint on the same surface, and on another surface (a disocclusion) far outside.
#define BINDING_TMP_INDIRECT 0
#define BINDING_TMP_GPOS 1
#define BINDING_TMP_GNORMAL 2
#define BINDING_TMP_HIST_IN 3
#define BINDING_TMP_HGEOM 4
#define BINDING_TMP_HIST_OUT 6
#define MAX_ACCUMULATE 256
// The largest finite fp16 value: the history's means are clamped to it
// (indirect_temporal.comp). Frame counts up to MAX_ACCUMULATE are exact in fp16 (≤ 2048).
#define HISTORY_HALF_MAX 65504.0
#define TEMPORAL_PLANE_TOL 2.0
#define TEMPORAL_DIST_TOL 8.0
#define TEMPORAL_NORMAL_COS 0.9063
// Bits of FrameUniforms.temporal.w, both tests only: FROZEN keeps the history as it is
// (BOUNCE_FREEZE_HISTORY), POISON makes some pixels' irradiance NaN before the
// accumulation (BOUNCE_POISON_INDIRECT, the positive control of its finite guard).
#define TEMPORAL_FROZEN 1
#define TEMPORAL_POISON 2
// The history's gradient (indirect_gradient.comp, --gradient-strata S with --accumulate;
// beyond the thesis, after A-SVGF's temporal gradients): the low-res samples are cut into
// strata of S x S; each frame one sample per stratum is kept (its irradiance's luminance
// and its low-res coordinate), and in a frame whose light differs from the previous
// frame's, that sample is gathered again at the same surface point with the same pattern
// (the previous frame's rotation) against this frame's RSM. |sum(now - before)| /
// sum(max(now, before)) over the 3 x 3 strata around (GRADIENT_RADIUS), times
// GRADIENT_GAIN and clamped to [0, 1], is the share of the history the temporal pass drops
// there. The sum is signed because a moved RSM resamples the scene: each stratum's
// estimate changes by a zero-mean amount even where the light's effect does not, which
// cancels in the sum, while a real change is coherent over the strata. An unchanged light
// re-gathers nothing and drops nothing (gradient 0 exactly). Measured with `bench --path`
// at 128², 16 frames, --accumulate 16, S = 3, indirect rel RMSE of room-side / default /
// bunny (flicker of the default room's sweep):
//   30° light sweep: no gradient 21.5 / 13.5 / 11.4 % (0.032); gain 1: 21.1 / 13.5 /
//   11.4 % (0.035); gain 2: 20.7 / 13.5 / 11.4 % (0.039); gain 4: 20.0 / 13.7 / 11.5 %
//   (0.052);
//   90° light jump: no gradient 48.8 / 16.6 / 15.0 %, lag > 11 / 1 / 2; gain 1: 30.5 /
//   16.3 / 14.6 %, lag 3 / 1 / 2; gain 2: 27.8 / 16.0 / 14.2 %, lag 0 / 1 / 1; gain 4:
//   27.8 / 15.8 / 13.5 %, lag 0 / 0 / 0.
// The unsigned sum (sum |now - before|) at gain 2: 19.8 / 13.6 / 11.4 % on the sweep with
// flicker 0.047, and 27.7 / 15.1 % on the jump; it sees the resampling as change.
#define BINDING_TMP_GRADIENT 9
#define BINDING_GRD_LOWRES 0
#define BINDING_GRD_HGEOM 1
#define BINDING_GRD_SAMPLES 3
#define BINDING_GRD_OUT 4
#define GRADIENT_RADIUS 1
// The history fill (indirect_interpolate_history.comp, --fallback-history R with
// --accumulate): a pixel the interpolation cannot serve takes its valid history instead of
// a fallback gather, unless the history averages fewer than HISTORY_FILL_MATURE of the N
// frames --accumulate N averages or the temporal gradient drops more than
// HISTORY_FILL_MAX_DROP of it, and gathers again every R-th frame. Measured at 64²,
// --accumulate 16, still camera, error against the exact model after 16 frames: a
// threshold of 0.5 with R = 4 gave 0.169 against 0.159 without the fill (the pixels
// gathered 10 times instead of 16); at 1.0 the first N frames are those without it. Its indirect alpha is then HISTORY_FILLED (0:
// interpolated, 1: the fallback gathered).
#define BINDING_FILL_HIST_IN 0
#define BINDING_FILL_HGEOM 1
#define BINDING_FILL_GRADIENT 3
#define HISTORY_FILLED 2.0
#define HISTORY_FILL_MAX_DROP 0.25
#define HISTORY_FILL_MATURE 1.0
#define MAX_FALLBACK_HISTORY 64
#define MAX_GRADIENT_STRATA 8
#define GRADIENT_GAIN 2.0
// Flux importance sampling over the whole RSM (beyond the thesis;
// --flux-samples M, passes/flux_sampling.rs, shaders/flux_pyramid.comp, flux_draw.comp): a sum pyramid
// of the RSM's flux (r + g + b per texel, every layer) and FLUX_VPLS texels drawn from it
// in proportion to their flux, once per frame; each receiver gathers M of them in addition
// to the Eq. 3 disc, and the two are combined by multiple importance sampling (balance
// heuristic, indirect_common.glsl gather_mis). The drawn list: FLUX_VPL_HEADER uints
// (x = the flux total's float bits, y = texels drawn), then one uint per texel: x | y <<
// 12 | layer << 24 (RSM sizes up to 4096). Header [4 + k]: light k's flux total's float
// bits (the gather's light selection; several lights, gather_lights).
#define BINDING_IND_FLUX_VPLS 12
// --reservoir-history: the low-res gather's kept reservoirs (two halves, this frame's and
// the last's), and the temporal history's geometry (what the last frame's pixels saw).
#define BINDING_IND_RESERVOIRS 13
#define BINDING_IND_HGEOM 14
#define BINDING_FLX_RSM_FLUX 0
#define BINDING_FLX_PYRAMID 1
#define BINDING_FLX_VPLS 2
#define FLUX_VPLS 4096
// Largest RSM with flux sampling: the packed texel's 12-bit coordinates (Settings::validate
// refuses larger ones).
#define FLUX_MAX_RSM_SIZE 4096
#define FLUX_VPL_HEADER 12
#define BINDING_FLX_LEVELS 3
#define FLUX_GROUP 64
// --flux-combine (FrameUniforms.flux.y): the disc owns its disc and the flux samples the
// rest, or the balance heuristic over the whole map.
#define FLUX_COMBINE_OUTSIDE 0
#define FLUX_COMBINE_BALANCE 1
// The level table's "level 0 is the RSM itself" mark (flux_pyramid.glsl).
#define FLUX_LEVEL_RSM 0xffffffffu

// SSAO: most samples per pixel (kernel array size), the rotation-noise tile size,
// and the blur modes.
#define MAX_SSAO_SAMPLES 64
#define SSAO_NOISE_SIZE 4
#define BLUR_BOX 0
#define BLUR_BILATERAL 1
// The bilateral blur's normal weight max(n_c . n_q, 0)^8 (computed by squaring in
// ssao_blur.comp: keep a power of two, 8).
#define SSAO_BLUR_NORMAL_POWER 8

// Buffer views written by the composite pass (`bounce render --view`).
#define VIEW_FINAL 0
#define VIEW_DIRECT 1
#define VIEW_AO 2
#define VIEW_AO_RAW 3
#define VIEW_NORMAL 4
#define VIEW_DEPTH 5
#define VIEW_ALBEDO 6
#define VIEW_POSITION 7
#define VIEW_RSM_FLUX 8
#define VIEW_RSM_NORMAL 9
#define VIEW_RSM_POSITION 10
#define VIEW_INDIRECT_LOWRES 11
#define VIEW_INDIRECT 12
#define VIEW_FALLBACK_MASK 13

// Tone mapping of the display image (FrameUniforms.modes.y; bounce::output::Tonemap).
#define TONEMAP_NONE 0
#define TONEMAP_REINHARD 1
#define TONEMAP_ACES 2

// Shadow-map filtering: PCF kernel radius in texels ((2r+1)^2 hardware-compare taps).
#define PCF_RADIUS 1

// Light kinds (FrameUniforms.light_info[k].x). A spot light has one shadow map / RSM layer;
// a point light has CUBE_FACES layers, one per cube face, in the order +X -X +Y -Y +Z -Z,
// each a 90-degree square frustum along its axis (face_view_proj[face]).
// A directional light (a sun) has one orthographic layer: its rays all travel along
// light_dir, light_radiance is the irradiance (W/m^2) on a surface facing them, light_pos
// the middle of the box's near face (distances along the light start there: light_depth
// in frame.glsl) and spot_cos.w the world size of a texel.
#define LIGHT_SPOT 0
#define LIGHT_POINT 1
#define LIGHT_DIRECTIONAL 2
#define CUBE_FACES 6
// Several lights (any mix of the kinds): at most MAX_LIGHTS per scene (scene::MAX_LIGHTS),
// their shadow map / RSM layers consecutive in one array of at most MAX_LIGHT_LAYERS
// (= MAX_LIGHTS * CUBE_FACES: every light a point light). Direct light sums them; the
// indirect gather draws each Eq. 3 sample from one light, picked in proportion to the
// light's RSM flux (the flux pyramid's per-light totals, FLUX_VPL_HEADER), so several
// lights cost one gather (indirect_common.glsl, gather_lights).
#define MAX_LIGHTS 8
#define MAX_LIGHT_LAYERS 48
// Wide cones (Settings::wide_spot = cube, the default): a spot whose outer half-angle is
// above this many degrees renders its shadow map and RSM as the point light's CUBE_FACES
// layers (a single perspective map of such a cone is stretched towards its rim), with the
// cone falloff applied; faces wholly outside the cone are not rendered (flux 0, no
// occluder). Its kind stays LIGHT_SPOT, its layers (light_info[k].z) are CUBE_FACES.
#define WIDE_SPOT_DEG 60

#define PI 3.14159265358979

#ifdef __cplusplus
#error "shared.h is read by GLSL and by build.rs only"
#endif

#ifdef GL_core_profile
// Every member is 16 bytes wide (vec4, uvec4, mat4), so std140 equals the tightly packed
// #[repr(C)] Rust struct `bounce::renderer::FrameUniforms`; a unit test there computes the
// std140 offsets of this declaration and compares them with Rust's field by field.
// Integers (modes, switches, counts) travel in uvec4s, never as floats; floats are
// quantities of float math (the image size in `screen` included: exact up to 2^24).
struct FrameUniforms {
    mat4 view_proj;        // camera
    mat4 inv_view_proj;
    mat4 light_view_proj;  // the first light's first layer (the G-buffer's light-space position, thesis 3.1)
    vec4 camera_pos;       // xyz, w = near
    vec4 light_pos[MAX_LIGHTS];      // per light (light k: [k]; light_layers.y of them): xyz, w = 1
    vec4 light_dir[MAX_LIGHTS];      // xyz normalized spot axis or directional light's travel direction (point light: zero), w = unused
    vec4 light_radiance[MAX_LIGHTS]; // rgb = intensity * colour (W/sr; directional: irradiance, W/m^2), a = unused
    vec4 spot_cos[MAX_LIGHTS];       // x = cos(inner), y = cos(outer) (point, directional light: -1, -1), z = [0] only: the normal offset of every light (texels, direct_light.frag), w = texel size at axial distance 1 (2 tan(h) / N; cube faces 2 / N; directional: the texel's world size)
    vec4 screen;           // x = width, y = height, z = 1/width, w = 1/height
    vec4 ambient;          // rgb = ambient radiance, a = exposure
    vec4 misc;             // x = camera far, y = visibility thickness (world units), z = 1 / shadow map size, w = r_max of Eq. 3 (RSM uv units)
    vec4 bounds_min;       // scene bounds (xyz), for the position view; w = unused
    vec4 bounds_max;       // w = unused
    vec4 interp;           // x = position threshold (low-res spacings), y = cos(normal threshold), z = pixel footprint at distance 1, w = intensity scale
    uvec4 modes;           // x = VIEW_* of the image, y = TONEMAP_* of the display image, z = the first light's LIGHT_* (each light's: light_info[k].x), w = VISIBILITY_RSM / VISIBILITY_RSM_CAMERA (0: off)
    uvec4 switches;        // 0/1: x = shadow-map test, y = AO in use, z = skip background pixels, w = indirect light
    uvec4 counts;          // x = RSM size (texels per side), y = low-res scale (pixels per sample; 1 without interpolation), z = Eq. 3 samples, w = visibility march steps (0: off)
    uvec4 light_layers;    // x = shadow map / RSM layers of all lights, y = lights (0 ..= MAX_LIGHTS), z, w = unused
    uvec4 light_info[MAX_LIGHTS];    // per light: x = LIGHT_*, y = its first layer, z = its layers (1 or CUBE_FACES: a point light or a wide spot), w = bit mask of its layers rendered (a wide spot's faces outside the cone and a light without flux are not)
    uvec4 layer_light[MAX_LIGHT_LAYERS / 4]; // the light of layer k: layer_light[k / 4][k % 4]
    mat4 face_view_proj[MAX_LIGHT_LAYERS]; // layer k's view-projection (a light's layers are consecutive: its cube faces in CUBE_FACES order, or its one map); the rest unused
    mat4 inv_face_view_proj[MAX_LIGHT_LAYERS]; // their inverses (texel footprints, indirect_common.glsl)
    uvec4 technique;       // beyond the thesis: x = per-pixel pattern rotation: 0 = off, else the weight's exponent (1 unbiased, 2 thesis), y = AO on the indirect term (1) or only on the ambient term (0), z = interpolation test: 0 = distance (thesis), 1 = tangent plane, w = 0 always (a run-time zero: camera_view_proj in frame.glsl)
    mat4 prev_view_proj;   // the previous frame's view_proj (--accumulate; else view_proj)
    uvec4 temporal;        // --accumulate: x = frame index (the pattern's per-frame rotation; 0 when off), y = most frames averaged (0: off), z = history valid (0 in a renderer's first frame), w = TEMPORAL_FROZEN | TEMPORAL_POISON bits (tests only)
    uvec4 flux;            // --flux-samples: x = flux-importance samples per receiver (0: off), y = FLUX_COMBINE_*, z, w = unused
    uvec4 fallback;        // the fallback gathers' Eq. 3 pattern (--fallback-samples): x = its first sample in the pattern buffer, y = its samples, z = --fallback-window W, w = 1 when W > 0
    uvec4 history;         // with --accumulate: x = --gradient-strata, low-res samples per side of a gradient stratum (0: off), y = 1 when the light differs from the previous frame's (the gradient re-gathers), z = --fallback-history R (0: off), w = unused
    mat4 prev_inv_view_proj; // the previous frame's inv_view_proj (--accumulate: the history's positions from its distances, history_geometry.glsl; else inv_view_proj)
    vec4 prev_camera_pos;  // the previous frame's camera_pos (likewise)
    uvec4 resample;        // x = --visibility-samples K: the visibility tests per receiver, of samples resampled by their unshadowed irradiance (0: every sample is tested; indirect_resample.glsl), y = --reservoir-history H: frames of candidates a low-res gather's reservoir keeps (0: off), z, w = unused
};
#endif

#endif
