#version 450
// The environment through the camera: the world direction of each pixel into the cube map.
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
layout(location = 0) out vec4 frag_color;
void main() {
    vec4 p = WorldFromClip * vec4(ndc, 1.0, 1.0);
    vec3 d = normalize(p.xyz / p.w - CameraEye.xyz);
    frag_color = vec4(textureLod(samplerCube(skyMap, skySampler), d, 0.0).rgb, 1.0);
}
