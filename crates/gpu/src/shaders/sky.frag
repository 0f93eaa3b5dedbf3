#version 450
// The environment through the camera: the world direction of each pixel into the cube map, or
// (SKY_LATLONG) into the lat-long source itself, as the CPU renderer looks the sky up.
layout(location = 0) in vec2 ndc;
layout(set = 0, binding = 0) uniform Camera {
    mat4 ModelViewMatrix;
    mat4 pvmMatrix;
    mat4 NormalMatrix;
    mat4 ViewMatrix;
    mat4 ViewInverse;
    mat4 WorldFromClip;
    vec4 CameraEye;
};
layout(set = 1, binding = 0) uniform textureCube skyMap;
layout(set = 1, binding = 1) uniform sampler skySampler;
layout(set = 1, binding = 2) uniform texture2D skyLatlong;
layout(set = 1, binding = 3) uniform sampler wrapUSampler;
const float PI = 3.14159265358979;
layout(location = 0) out vec4 frag_color;
void main() {
    vec4 p = WorldFromClip * vec4(ndc, 1.0, 1.0);
    vec3 d = normalize(p.xyz / p.w - CameraEye.xyz);
#ifdef SKY_LATLONG
    // -Z at the centre, +X at u = 0.75, +Y on the top row
    vec2 uv = vec2(0.5 + atan(d.x, -d.z) / (2.0 * PI), acos(clamp(d.y, -1.0, 1.0)) / PI);
    frag_color = vec4(textureLod(sampler2D(skyLatlong, wrapUSampler), uv, 0.0).rgb, 1.0);
#else
    frag_color = vec4(textureLod(samplerCube(skyMap, skySampler), d, 0.0).rgb, 1.0);
#endif
}
