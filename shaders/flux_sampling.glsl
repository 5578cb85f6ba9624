// Shared by the flux pyramid (flux_pyramid.glsl) and the gather that reads its draws
// (indirect_common.glsl; shared.h, FLUX_*).

// A texel's weight: r + g + b of its flux (>= 0: the RSM writes no negative flux), 0 for
// an empty texel (flux.a = its area, 0 where no geometry was rendered, as vpl_irradiance
// tests). The gather's probability of texel p is texel_weight(p) / total.
float texel_weight(vec4 flux) {
    return flux.a > 0.0 ? max(flux.r + flux.g + flux.b, 0.0) : 0.0;
}
