// Resampled visibility (beyond the thesis; --visibility-samples K), included by
// indirect_common.glsl after the visibility march it uses.
//
// A gather sums g_i V_i over its samples: g_i the sample's weighted, unshadowed
// irradiance (vpl_irradiance), V_i its visibility (vpl_visibility, a march of
// counts.w points). The march is most of the gather's cost. Resampled importance
// sampling (Talbot et al. 2005; the first step of ReSTIR, Bitterli et al. 2020) tests only
// K of them: each of K reservoirs streams over the samples and keeps sample j with
// probability p_j / P (p_j = g_j.r + g_j.g + g_j.b > 0, P = their sum), and
//   E = (P / K) sum_k V_(j_k) g_(j_k) / p_(j_k),
// whose expectation over the choices is sum_i g_i V_i exactly: unbiased for the gather
// it replaces (the same samples, every one tested), with more variance where visibility
// varies among the receiver's samples. K = 0 keeps the every-sample gather.
//
// The reservoirs' random numbers come from the pixel and GATHER_FRAME (deterministic per
// frame; the temporal gradient re-gathers a previous frame's sample with that frame's
// numbers), one 24-bit uniform per reservoir per sample.
// Guards: a sample whose p is not positive (no light, or NaN from a degenerate texel:
// `!(p > 0)` is true for NaN) is never kept and adds nothing to P, so P > 0 exactly when
// some sample was kept, and a kept sample's p > 0 makes g / p finite (g / p <= 1 per
// channel). With P = 0 (no sample has light) the estimate is 0, not 0 / 0.
// Compiled only in the gathers' RESAMPLED_VISIBILITY variants (shaders::for_gather picks
// them when the setting acts): inlined at each of the gathers' call sites of
// vpl_irradiance, the reservoirs' loops made lavapipe's compile of the several-lights
// gather run past the 60 s fence timeout. The exact model (indirect_exact.comp) has no
// such variant: the reference tests every texel whatever the setting.

#ifdef RESAMPLED_VISIBILITY
uint resample_tests;
vec3 resample_receiver;
float resample_total;
uint resample_state;
vec3 resample_g[MAX_VISIBILITY_SAMPLES];
vec3 resample_xp[MAX_VISIBILITY_SAMPLES];
int resample_light[MAX_VISIBILITY_SAMPLES];
// The kept sample's texel and its weight w (g = w f, f its Eq. 1 irradiance), which
// --reservoir-history keeps (indirect_reservoirs.glsl); and with that reuse, each
// reservoir's total weight per frame (the frames' mean of P), set by reservoir_reuse.
// (texel and weight only in the KEPT_RESERVOIRS variants: stored at every call site in
// all of them, they made the cold compile of the other resampled gathers pass the fence
// timeout.)
#ifdef KEPT_RESERVOIRS
ivec3 resample_texel[MAX_VISIBILITY_SAMPLES];
float resample_weight[MAX_VISIBILITY_SAMPLES];
#endif
float resample_sum[MAX_VISIBILITY_SAMPLES];
bool resample_reused;

// Starts the reservoirs of the receiver x at `pixel` (gather).
void resample_begin(vec3 x, ivec2 pixel) {
    resample_tests = min(frame.resample.x, uint(MAX_VISIBILITY_SAMPLES));
    resample_receiver = x;
    resample_total = 0.0;
    resample_reused = false;
    resample_state = pcg_hash(uint(pixel.x) * 73856093u ^ uint(pixel.y) * 19349663u ^
                              GATHER_FRAME * 83492791u ^ 0x9e3779b9u);
}

// Sample g = w f (weighted, unshadowed) of the pixel light at xp (RSM texel `texel`) of
// light li: streamed through the reservoirs. True when resampling is on (the sample then
// adds nothing by itself).
bool resample_candidate(vec3 g, float w, ivec3 texel, vec3 xp, int li) {
    if (resample_tests == 0u) return false;
    float p = g.r + g.g + g.b;
    if (!(p > 0.0)) return true;
    resample_total += p;
    for (uint k = 0u; k < uint(MAX_VISIBILITY_SAMPLES); ++k) {
        if (k >= resample_tests) break;
        resample_state = resample_state * 747796405u + 2891336453u;
        float u = float(pcg_hash(resample_state) >> 8u) * (1.0 / 16777216.0);
        if (u * resample_total < p) {
            resample_g[k] = g;
            resample_xp[k] = xp;
            resample_light[k] = li;
#ifdef KEPT_RESERVOIRS
            resample_texel[k] = texel;
            resample_weight[k] = w;
#endif
        }
    }
    return true;
}

// The reservoirs' estimate of the streamed samples' shadowed sum (0 when off): each
// reservoir's kept sample, V g / p times the total P (with --reservoir-history its own
// mean total over its frames, resample_sum; a reservoir with total 0 kept nothing).
vec3 resample_end() {
    if (resample_tests == 0u) return vec3(0.0);
    vec3 e = vec3(0.0);
    for (uint k = 0u; k < uint(MAX_VISIBILITY_SAMPLES); ++k) {
        if (k >= resample_tests) break;
        float total = resample_reused ? resample_sum[k] : resample_total;
        if (!(total > 0.0)) continue;
        vec3 g = resample_g[k];
        float v = vpl_visibility(resample_receiver, resample_xp[k], resample_light[k]);
        e += v * g * (total / (g.r + g.g + g.b));
    }
    return e / float(resample_tests);
}
#endif
