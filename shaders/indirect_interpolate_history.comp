#version 450
#extension GL_GOOGLE_include_directive : require
// Screen-space interpolation (thesis 3.4, indirect_interpolate.glsl) whose failed pixels
// take their temporal history where it is valid (--fallback-history R with --accumulate).
#define HISTORY_FILL
#include "indirect_interpolate.glsl"
