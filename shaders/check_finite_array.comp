#version 450
#extension GL_GOOGLE_include_directive : require
#include "check_finite.glsl"
layout(set = 0, binding = 0) uniform sampler2DArray img;
void main() {
    ivec3 p = ivec3(gl_GlobalInvocationID.xyz);
    if (any(greaterThanEqual(p, textureSize(img, 0)))) return;
    check(texelFetch(img, p, 0));
}
