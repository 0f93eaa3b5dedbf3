#version 450
// The lecture's fragment shaders, ported to GLSL 450 (variants as in reflect.vert): the
// reflection looked up in the sphere map or the cube map and combined with the base colour,
// one variant per blend: BLEND_ENV (env alone), BLEND_ADD (color + env * k), BLEND_MIX
// (mix(base, env, k)), BLEND_MULTIPLY (env * base), or MATTE (the base colour, no reflection);
// FRESNEL weighs the reflection by Schlick's term, TEXTURED multiplies the base colour by its
// texture, HALF_TARGET keeps the output finite in a 16-bit float target.

#if defined(SPHERE) || defined(CUBE_EYE) || defined(MATCAP)
#define EYE_SPACE
#endif
#if defined(MATTE) || (defined(PER_VERTEX) && !defined(FRESNEL) && !defined(MATCAP))
#define NO_FRAME
#endif
#if defined(PER_VERTEX) && !defined(MATCAP) && !defined(MATTE)
#define REFLECT_PER_VERTEX
#endif

layout(location = 0) in vec2 tex_coord;
#ifndef NO_FRAME
layout(location = 1) in vec3 frame_view;
layout(location = 2) in vec3 frame_normal;
#endif
#ifdef REFLECT_PER_VERTEX
#ifdef SPHERE
layout(location = 3) in vec2 sphere_coord;
#else
layout(location = 3) in vec3 reflected;
#endif
#endif

layout(set = 0, binding = 0) uniform Camera {
    mat4 ModelViewMatrix;
    mat4 pvmMatrix;
    mat4 NormalMatrix;
    mat4 ViewMatrix;
    mat4 ViewInverse;
    mat4 WorldFromClip;
    vec4 CameraEye;
};
layout(set = 1, binding = 0) uniform Material {
    vec4 base_color;
    vec4 weight;            // x: k for add and mix, 1 for env and multiply
};
layout(set = 1, binding = 1) uniform texture2D envMap;
layout(set = 1, binding = 2) uniform textureCube cubeMap;
layout(set = 1, binding = 3) uniform texture2D colorMap;
layout(set = 1, binding = 4) uniform sampler linearSampler;
layout(set = 1, binding = 5) uniform sampler repeatSampler;
layout(set = 1, binding = 6) uniform sampler wrapUSampler;

const float PI = 3.14159265358979;

layout(location = 0) out vec4 frag_color;

void main() {
    vec3 color = base_color.rgb;
#ifdef TEXTURED
    // one level, as the CPU renderer samples it
    color *= textureLod(sampler2D(colorMap, repeatSampler), tex_coord, 0.0).rgb;
#endif
#ifdef MATTE
    vec3 outc = color;
#else
#ifndef NO_FRAME
    // the view direction and the normal facing the viewer (both sides of a surface reflect)
    vec3 e = normalize(frame_view);
    vec3 n = normalize(frame_normal);
    if (dot(n, e) > 0.0) n = -n;
#endif
    vec3 env;
#if defined(MATCAP)
    // the normal as it is interpolated per vertex, normalized per pixel
#ifdef PER_VERTEX
    vec3 q = frame_normal;
#else
    vec3 q = normalize(frame_normal);
#endif
    vec2 uv = vec2(q.x * 0.5 + 0.5, q.y * 0.5 + 0.5);
    env = textureLod(sampler2D(envMap, linearSampler), vec2(uv.x, 1.0 - uv.y), 0.0).rgb;
#elif defined(DIRECT)
    // lat-long: -Z at the centre, +X at u = 0.75, +Y on the top row
#ifdef PER_VERTEX
    vec3 r = normalize(reflected);
#else
    vec3 r = reflect(e, n);
#endif
    vec2 uv = vec2(0.5 + atan(r.x, -r.z) / (2.0 * PI), acos(clamp(r.y, -1.0, 1.0)) / PI);
    env = textureLod(sampler2D(envMap, wrapUSampler), uv, 0.0).rgb;
#elif defined(SPHERE)
#ifdef PER_VERTEX
    vec2 st = sphere_coord;
#else
    vec3 r = reflect(e, n);
    float m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
    vec2 st = (m > 0.0) ? vec2(r.x / m + 0.5, r.y / m + 0.5) : vec2(1.0, 0.5);
#endif
    // the stored sphere map is upright: row 0 holds t near 1
    env = textureLod(sampler2D(envMap, linearSampler), vec2(st.s, 1.0 - st.t), 0.0).rgb;
#else
#ifdef PER_VERTEX
    vec3 r = reflected;
#elif defined(CUBE_EYE)
    vec3 r = mat3(ViewInverse) * reflect(e, n);
#else
    vec3 r = reflect(e, n);
#endif
    env = textureLod(samplerCube(cubeMap, linearSampler), r, 0.0).rgb;
#endif
    float w = weight.x;
#ifdef FRESNEL
    float c = 1.0 - clamp(-dot(n, e), 0.0, 1.0);
    w = w + (1.0 - w) * c * c * c * c * c;
#endif
#if defined(BLEND_ADD)
    vec3 outc = color + env * w;
#elif defined(BLEND_MIX)
    vec3 outc = mix(color, env, w);
#elif defined(BLEND_MULTIPLY)
    vec3 outc = env * color * w;
#else
    vec3 outc = env * w;
#endif
#endif
#ifdef HALF_TARGET
    // finite in a 16-bit float target
    outc = min(outc, vec3(65504.0));
#endif
    frag_color = vec4(outc, 1.0);
}
