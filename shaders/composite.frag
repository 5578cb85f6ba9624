#version 450
#extension GL_GOOGLE_include_directive : require
// Composite: final = direct + albedo * ambient; writes the linear HDR image and, through
// an sRGB attachment, the tone-mapped (exposure + clamp) display image.
#include "frame.glsl"
layout(set = 1, binding = BINDING_DIRECT) uniform sampler2D direct_tex;
layout(set = 1, binding = BINDING_COMPOSITE_ALBEDO) uniform sampler2D albedo_tex;
layout(location = 0) out vec4 out_hdr;
layout(location = 1) out vec4 out_ldr;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 c = texelFetch(direct_tex, p, 0).rgb + texelFetch(albedo_tex, p, 0).rgb * frame.ambient.rgb;
    out_hdr = vec4(c, 1.0);
    out_ldr = vec4(clamp(c * frame.ambient.a, 0.0, 1.0), 1.0);
}
