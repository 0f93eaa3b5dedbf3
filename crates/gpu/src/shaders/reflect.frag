#version 450
// The lecture's fragment shaders, ported to GLSL 450 (variants as in reflect.vert): the
// reflection looked up in the sphere map or the cube map and combined with the base colour,
// one variant per blend: BLEND_ENV (env alone), BLEND_ADD (color + env * k), BLEND_MIX
// (mix(base, env, k)), BLEND_MULTIPLY (env * base), or MATTE (the base colour, no reflection);
// FRESNEL weighs the reflection by Schlick's term, TEXTURED multiplies the base colour by its
// texture, HALF_TARGET keeps the output finite in a 16-bit float target. PBR is the glTF
// metallic-roughness model lit by the prefiltered lighting (the split sum, as the CPU
// renderer's: crates/gpu/src/lighting.rs says what each map holds), PBR_MATTE its Lambertian
// layer alone; both per pixel in world space whatever the mapping, TEXTURED_MR reads the
// metallic-roughness texture; EXACT_LEVEL reads the level made for the object's roughness
// instead of the chain, DIFFUSE_SH the SH9 instead of the irradiance cube, METAL leaves the
// diffuse layer out (metallic 1). LOCAL_PROBES (cube mapping) reads the scene's local probes
// with parallax correction (crates/gpu/src/local_probes.rs), as the CPU renderer does: their
// cube maps for mirrors, their baked lighting for the material model.

#if defined(SPHERE) || defined(CUBE_EYE) || defined(MATCAP)
#define EYE_SPACE
#endif
#if defined(PBR) || defined(PBR_MATTE)
#define MATERIAL_MODEL
#endif
#if defined(MATTE) || (defined(PER_VERTEX) && !defined(FRESNEL) && !defined(MATCAP) && !defined(MATERIAL_MODEL) && !defined(LOCAL_PROBES))
#define NO_FRAME
#endif
#if defined(PER_VERTEX) && !defined(MATCAP) && !defined(MATTE) && !defined(MATERIAL_MODEL)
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
    vec4 pbr;               // metallic, roughness
};
layout(set = 1, binding = 1) uniform texture2D envMap;
layout(set = 1, binding = 2) uniform textureCube cubeMap;
layout(set = 1, binding = 3) uniform texture2D colorMap;
layout(set = 1, binding = 4) uniform sampler linearSampler;
layout(set = 1, binding = 5) uniform sampler repeatSampler;
layout(set = 1, binding = 6) uniform sampler wrapUSampler;
layout(set = 1, binding = 7) uniform textureCubeArray specChain;
layout(set = 1, binding = 8) uniform texture2D dfgTable;
layout(set = 1, binding = 9) uniform textureCube irradianceMap;
layout(set = 1, binding = 10) uniform textureCube exactLevel;
layout(set = 1, binding = 11) uniform LightingBlock {
    vec4 sh[9];             // the irradiance form, each coefficient times its basis constant
    vec4 chain;             // levels, mips of the array, 1: multiple scattering
    vec4 dfg;               // x: the table's nodes a side
};
layout(set = 1, binding = 12) uniform texture2D metalRoughMap;
layout(set = 1, binding = 13) uniform textureCubeArray localProbes;
layout(set = 1, binding = 14) uniform ProbeBlock {
    vec4 probe_info;        // x: probes, y: 1 for parallax correction, z: levels, w: mips
    vec4 probe_pos[8];
    vec4 shape_min[8];      // a box's min corner, or a sphere's centre and radius (w)
    vec4 shape_max[8];      // a box's max corner; w: 1 for a sphere
    vec4 infl_min[8];
    vec4 infl_max[8];       // w: the blend distance
    vec4 probe_sh[72];      // probe k's SH9 (irradiance form) at 9k..9k+8
};
layout(set = 1, binding = 15) uniform textureCubeArray probeChains;
layout(set = 1, binding = 16) uniform textureCubeArray probeIrradiance;

const float PI = 3.14159265358979;

#ifdef MATERIAL_MODEL
// level k of the chain: layer k, at its mip
vec3 chain_level(vec3 r, float k) {
    return textureLod(samplerCubeArray(specChain, linearSampler), vec4(r, k), min(k, chain.y - 1.0)).rgb;
}

// the GGX-filtered radiance about r: the level made for this roughness, else the chain's two
// levels about it blended
vec3 prefiltered(vec3 r, float roughness) {
#ifdef EXACT_LEVEL
    return textureLod(samplerCube(exactLevel, linearSampler), r, 0.0).rgb;
#else
    float top = chain.x - 1.0;
    float l = roughness * top;
    float k = min(floor(l), top);
    float t = l - k;
    vec3 a = chain_level(r, k);
    if (t <= 0.0 || k + 1.0 > top) {
        return a;
    }
    return mix(a, chain_level(r, k + 1.0), t);
#endif
}

// (A, B) of the split sum, the table registered on its corners
vec2 dfg_at(float nv, float roughness) {
    vec2 uv = (vec2(nv, roughness) * (dfg.x - 1.0) + 0.5) / dfg.x;
    return textureLod(sampler2D(dfgTable, linearSampler), uv, 0.0).rg;
}

// the cosine-weighted radiance over pi about n
vec3 irradiance_at(vec3 n) {
#ifdef DIFFUSE_SH
    float x = n.x, y = n.y, z = n.z;
    vec3 e = sh[0].rgb + sh[1].rgb * y + sh[2].rgb * z + sh[3].rgb * x
        + sh[4].rgb * (x * y) + sh[5].rgb * (y * z) + sh[6].rgb * (3.0 * z * z - 1.0)
        + sh[7].rgb * (x * z) + sh[8].rgb * (x * x - y * y);
    return max(e, vec3(0.0));
#else
    return textureLod(samplerCube(irradianceMap, linearSampler), n, 0.0).rgb;
#endif
}
#endif

#ifdef LOCAL_PROBES
// the direction to read probe k in for the reflection r at p: to where the ray leaves the
// proxy (local_probe.rs: Proxy::exit, LocalProbe::lookup_dir)
vec3 probe_dir(int k, vec3 p, vec3 r) {
    if (probe_info.y < 0.5) {
        return r;
    }
    float t;
    if (shape_max[k].w > 0.5) {
        vec3 oc = p - shape_min[k].xyz;
        float rad = shape_min[k].w;
        float b = dot(oc, r);
        float disc = b * b - (dot(oc, oc) - rad * rad);
        if (disc < 0.0) {
            return r;
        }
        t = -b + sqrt(disc);
    } else {
        // a zero component leaves its slabs out, as on the CPU
        vec3 rs = vec3(r.x == 0.0 ? 1e-30 : r.x, r.y == 0.0 ? 1e-30 : r.y, r.z == 0.0 ? 1e-30 : r.z);
        vec3 t0 = (shape_min[k].xyz - p) / rs;
        vec3 t1 = (shape_max[k].xyz - p) / rs;
        vec3 far = max(t0, t1);
        t = min(far.x, min(far.y, far.z));
    }
    if (!(t > 0.0) || t > 1e30) {
        return r;
    }
    vec3 d = p + t * r - probe_pos[k].xyz;
    return dot(d, d) > 0.0 ? normalize(d) : r;
}

// probe k's weight at p: 0 outside its influence box, rising to 1 at the blend distance inside
float probe_weight(int k, vec3 p) {
    vec3 a = p - infl_min[k].xyz;
    vec3 b = infl_max[k].xyz - p;
    float inside = min(min(min(a.x, a.y), a.z), min(min(b.x, b.y), b.z));
    if (inside < 0.0) {
        return 0.0;
    }
    float bd = infl_max[k].w;
    return bd <= 0.0 ? 1.0 : min(inside / bd, 1.0);
}

// the probes averaged by weight, the environment's cube for what they leave (Frame::local_colour)
vec3 local_env(vec3 p, vec3 r) {
    int n = int(probe_info.x);
    float sum = 0.0;
    for (int k = 0; k < n; k++) {
        sum += probe_weight(k, p);
    }
    float scale = sum > 1.0 ? 1.0 / sum : 1.0;
    vec3 c = vec3(0.0);
    for (int k = 0; k < n; k++) {
        float w = probe_weight(k, p) * scale;
        if (w > 0.0) {
            vec4 at = vec4(probe_dir(k, p, r), float(k));
            c += w * textureLod(samplerCubeArray(localProbes, linearSampler), at, 0.0).rgb;
        }
    }
    float rest = 1.0 - min(sum * scale, 1.0);
    if (rest > 0.0) {
        c += rest * textureLod(samplerCube(cubeMap, linearSampler), r, 0.0).rgb;
    }
    return c;
}
#endif

#if defined(LOCAL_PROBES) && defined(MATERIAL_MODEL)
// level l of probe k's chain: layer k * levels + l, at its mip
vec3 probe_level(int k, vec3 d, float l) {
    vec4 at = vec4(d, float(k) * probe_info.z + l);
    return textureLod(samplerCubeArray(probeChains, linearSampler), at, min(l, probe_info.w - 1.0)).rgb;
}

// probe k's GGX-filtered radiance about d: its chain's two levels about the roughness
vec3 probe_prefiltered(int k, vec3 d, float roughness) {
    float top = probe_info.z - 1.0;
    float l = roughness * top;
    float lk = min(floor(l), top);
    float t = l - lk;
    vec3 a = probe_level(k, d, lk);
    if (t <= 0.0 || lk + 1.0 > top) {
        return a;
    }
    return mix(a, probe_level(k, d, lk + 1.0), t);
}

// probe k's cosine-weighted radiance over pi about n
vec3 probe_irradiance(int k, vec3 n) {
#ifdef DIFFUSE_SH
    float x = n.x, y = n.y, z = n.z;
    int b = 9 * k;
    vec3 e = probe_sh[b].rgb + probe_sh[b + 1].rgb * y + probe_sh[b + 2].rgb * z
        + probe_sh[b + 3].rgb * x + probe_sh[b + 4].rgb * (x * y) + probe_sh[b + 5].rgb * (y * z)
        + probe_sh[b + 6].rgb * (3.0 * z * z - 1.0) + probe_sh[b + 7].rgb * (x * z)
        + probe_sh[b + 8].rgb * (x * x - y * y);
    return max(e, vec3(0.0));
#else
    return textureLod(samplerCubeArray(probeIrradiance, linearSampler), vec4(n, float(k)), 0.0).rgb;
#endif
}

// the split sum's two integrals at p from the probes' lighting, the chain read in the
// parallax-corrected direction of r, blended by weight, the environment's lighting for what
// the weights leave (Frame::local_lighting)
void local_lighting(vec3 p, vec3 n, vec3 r, float roughness, out vec3 spec, out vec3 irr) {
    int count = int(probe_info.x);
    float sum = 0.0;
    for (int k = 0; k < count; k++) {
        sum += probe_weight(k, p);
    }
    float scale = sum > 1.0 ? 1.0 / sum : 1.0;
    spec = vec3(0.0);
    irr = vec3(0.0);
    for (int k = 0; k < count; k++) {
        float w = probe_weight(k, p) * scale;
        if (w > 0.0) {
#ifdef PBR
            spec += w * probe_prefiltered(k, probe_dir(k, p, r), roughness);
#endif
            irr += w * probe_irradiance(k, n);
        }
    }
    float rest = 1.0 - min(sum * scale, 1.0);
    if (rest > 0.0) {
#ifdef PBR
        spec += rest * prefiltered(r, roughness);
#endif
        irr += rest * irradiance_at(n);
    }
}
#endif

#ifdef LOCAL_PROBES
// the shaded point in world space
vec3 world_point() {
#ifdef CUBE_EYE
    return (ViewInverse * vec4(frame_view, 1.0)).xyz;
#else
    return CameraEye.xyz + frame_view;
#endif
}
#endif

layout(location = 0) out vec4 frag_color;

void main() {
    vec3 color = base_color.rgb;
#ifdef TEXTURED
    // one level, as the CPU renderer samples it
    color *= textureLod(sampler2D(colorMap, repeatSampler), tex_coord, 0.0).rgb;
#endif
#ifdef MATTE
    vec3 outc = color;
#elif defined(MATERIAL_MODEL)
    vec3 e = normalize(frame_view);
    vec3 n = normalize(frame_normal);
    if (dot(n, e) > 0.0) n = -n;
#ifdef EYE_SPACE
    e = mat3(ViewInverse) * e;
    n = mat3(ViewInverse) * n;
#endif
#ifdef PBR
    float metallic = pbr.x;
    float roughness = pbr.y;
#ifdef TEXTURED_MR
    vec4 mr = textureLod(sampler2D(metalRoughMap, repeatSampler), tex_coord, 0.0);
    roughness *= mr.g;
    metallic *= mr.b;
#endif
    metallic = clamp(metallic, 0.0, 1.0);
    roughness = clamp(roughness, 0.0, 1.0);
    float nv = max(dot(n, -e), 1e-4);
    vec2 ab = dfg_at(min(nv, 1.0), roughness);
    vec3 f0 = mix(vec3(0.04), color, metallic);
    float single = ab.x + ab.y;
    bool ms = chain.z > 0.5 && single > 0.0;
    vec3 comp = ms ? vec3(1.0) + f0 * (1.0 / single - 1.0) : vec3(1.0);
    float comp_d = ms ? 1.0 + 0.04 * (1.0 / single - 1.0) : 1.0;
    vec3 spec_albedo = (f0 * ab.x + vec3(ab.y)) * comp;
    float wd = max(1.0 - (0.04 * ab.x + ab.y) * comp_d, 0.0);
#ifdef LOCAL_PROBES
    vec3 spec_l, irr_l;
    local_lighting(world_point(), n, normalize(reflect(e, n)), roughness, spec_l, irr_l);
    vec3 outc = spec_l * spec_albedo;
#ifndef METAL
    outc += irr_l * color * (1.0 - metallic) * wd;
#endif
#else
    vec3 outc = prefiltered(reflect(e, n), roughness) * spec_albedo;
#ifndef METAL
    outc += irradiance_at(n) * color * (1.0 - metallic) * wd;
#endif
#endif
#else
#ifdef LOCAL_PROBES
    vec3 spec_l, irr_l;
    local_lighting(world_point(), n, n, 0.0, spec_l, irr_l);
    vec3 outc = irr_l * color;
#else
    vec3 outc = irradiance_at(n) * color;
#endif
#endif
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
#ifdef LOCAL_PROBES
    env = local_env(world_point(), normalize(r));
#else
    env = textureLod(samplerCube(cubeMap, linearSampler), r, 0.0).rgb;
#endif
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
