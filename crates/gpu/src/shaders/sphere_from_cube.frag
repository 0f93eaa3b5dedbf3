#version 450
// A sphere map for one view, made from a world-space cube map: each texel's (s, t) through the
// inverse of GL_SPHERE_MAP's formula gives the eye-space reflection vector
// r = (2 nx nz, 2 ny nz, 2 nz^2 - 1) of the mirror ball's normal n = (x, y, sqrt(1 - x^2 - y^2)),
// turned to world space and looked up in the cube map. Texels outside the disc stay empty.
layout(location = 0) in vec2 ndc;
layout(set = 0, binding = 0) uniform Camera {
    mat4 ModelViewMatrix;
    mat4 pvmMatrix;
    mat4 NormalMatrix;
    mat4 ViewMatrix;
    mat4 ViewInverse;
    mat4 WorldFromClip;     // here: world from eye
    vec4 CameraEye;
};
layout(set = 1, binding = 0) uniform textureCube skyMap;
layout(set = 1, binding = 1) uniform sampler skySampler;
layout(location = 0) out vec4 frag_color;
void main() {
    // ndc.y grows upwards, as the sphere map's t does
    float x = ndc.x;
    float y = ndc.y;
    float rr = x * x + y * y;
    if (rr > 1.0) {
        frag_color = vec4(0.0);
        return;
    }
    float nz = sqrt(1.0 - rr);
    vec3 r_eye = vec3(2.0 * x * nz, 2.0 * y * nz, 2.0 * nz * nz - 1.0);
    vec3 r = mat3(WorldFromClip) * r_eye;
    frag_color = vec4(textureLod(samplerCube(skyMap, skySampler), r, 0.0).rgb, 1.0);
}
