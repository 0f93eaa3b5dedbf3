#version 450
// The environment through the camera: the world direction of each pixel into the cube map.
layout(location = 0) in vec2 ndc;
layout(set = 0, binding = 0) uniform Sky {
    mat4 world_from_clip;
    vec4 camera_position;
};
layout(set = 0, binding = 1) uniform textureCube skyMap;
layout(set = 0, binding = 2) uniform sampler skySampler;
layout(location = 0) out vec4 frag_color;
void main() {
    vec4 p = world_from_clip * vec4(ndc, 1.0, 1.0);
    vec3 d = normalize(p.xyz / p.w - camera_position.xyz);
    frag_color = vec4(textureLod(samplerCube(skyMap, skySampler), d, 0.0).rgb, 1.0);
}
