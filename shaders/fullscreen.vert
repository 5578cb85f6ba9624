#version 450
// One triangle covering the viewport. Full-screen passes read their pixel with
// gl_FragCoord, so no varyings are passed.
void main() {
    vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(uv * 2.0 - 1.0, 0.0, 1.0);
}
