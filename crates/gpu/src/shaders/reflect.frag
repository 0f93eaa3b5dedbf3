#version 450
// The lecture's fragment shaders, ported to GLSL 450: the reflection looked up in the sphere
// map or the cube map and combined with the base colour (color + env * k, mix(base, env, k),
// env alone, env * base), per vertex as the seed does or per pixel.

layout(location = 0) in vec2 tex_coord;
layout(location = 1) in vec2 sphere_coord;
layout(location = 2) in vec3 reflected;
layout(location = 3) in vec3 eye_pos;
layout(location = 4) in vec3 eye_normal;
layout(location = 5) in vec3 world_pos;
layout(location = 6) in vec3 world_normal;

layout(set = 0, binding = 0) uniform Camera {
    mat4 ModelViewMatrix;
    mat4 pvmMatrix;
    mat4 NormalMatrix;
    mat4 ViewMatrix;
    mat4 WorldFromClip;
    vec4 CameraEye;
    vec4 mode;              // x: mapping, y: per vertex
};
layout(set = 1, binding = 0) uniform Material {
    vec4 base_color;
    vec4 blending;          // x: blend (0 env, 1 add, 2 mix, 3 multiply), y: k, z: fresnel,
                            // w: mirror
};
layout(set = 1, binding = 1) uniform texture2D envMap;
layout(set = 1, binding = 2) uniform textureCube cubeMap;
layout(set = 1, binding = 3) uniform texture2D colorMap;
layout(set = 1, binding = 4) uniform sampler linearSampler;
layout(set = 1, binding = 5) uniform sampler repeatSampler;

layout(location = 0) out vec4 frag_color;

void main() {
    vec3 color = base_color.rgb * texture(sampler2D(colorMap, repeatSampler), tex_coord).rgb;
    bool per_vertex = mode.y > 0.5;
    vec3 env;
    float cos_theta;
    if (mode.x < 0.5) {
        vec2 st = sphere_coord;
        vec3 e = normalize(eye_pos);
        vec3 n = normalize(eye_normal);
        if (dot(n, e) > 0.0) n = -n;
        cos_theta = -dot(n, e);
        if (!per_vertex) {
            vec3 r = reflect(e, n);
            float m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
            st = (m > 0.0) ? vec2(r.x / m + 0.5, r.y / m + 0.5) : vec2(1.0, 0.5);
        }
        // the stored sphere map is upright: row 0 holds t near 1
        env = textureLod(sampler2D(envMap, linearSampler), vec2(st.s, 1.0 - st.t), 0.0).rgb;
    } else {
        vec3 CameraPosition = -ViewMatrix[3].xyz * mat3(ViewMatrix);
        vec3 E = normalize(world_pos - CameraPosition);
        vec3 N = normalize(world_normal);
        if (dot(N, E) > 0.0) N = -N;
        cos_theta = -dot(N, E);
        vec3 r;
        if (per_vertex) {
            r = reflected;
        } else if (mode.x > 1.5) {
            vec3 e = normalize(eye_pos);
            vec3 n = normalize(eye_normal);
            if (dot(n, e) > 0.0) n = -n;
            r = vec3(inverse(ViewMatrix) * vec4(reflect(e, n), 0.0));
        } else {
            r = reflect(E, N);
        }
        env = textureLod(samplerCube(cubeMap, linearSampler), r, 0.0).rgb;
    }
    float k = blending.y;
    int blend = int(blending.x + 0.5);
    float w = (blend == 1 || blend == 2) ? k : 1.0;
    if (blending.z > 0.5) {
        float c = 1.0 - clamp(cos_theta, 0.0, 1.0);
        w = w + (1.0 - w) * c * c * c * c * c;
    }
    vec3 outc;
    if (blending.w < 0.5) {
        outc = color;
    } else if (blend == 0) {
        outc = env * w;
    } else if (blend == 1) {
        outc = color + env * w;
    } else if (blend == 2) {
        outc = mix(color, env, w);
    } else {
        outc = env * color * w;
    }
    frag_color = vec4(outc, 1.0);
}
