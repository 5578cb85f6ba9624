#version 450
#extension GL_GOOGLE_include_directive : require
#include "check_finite.glsl"
layout(set = 0, binding = 0) uniform sampler2D img;
void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, textureSize(img, 0)))) return;
    check(texelFetch(img, p, 0));
}
