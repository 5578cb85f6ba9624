#version 450
#extension GL_GOOGLE_include_directive : require
// Screen-space interpolation (thesis 3.4): indirect_interpolate.glsl.
#include "indirect_interpolate.glsl"
