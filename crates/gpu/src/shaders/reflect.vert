#version 450
// The lecture's vertex shaders, ported to GLSL 450. One source, compiled per variant: SPHERE
// (sphere mapping, the reflection in eye space), CUBE_EYE (cube mapping with the reflection
// computed in eye space and turned to world space) or neither (cube mapping in world space,
// the camera position taken from the view matrix); PER_VERTEX computes the reflection (and for
// sphere mapping the sphere map's (s, t)) here, as the seed does, instead of per pixel. DIRECT
// reads the world-space reflection from a lat-long map, MATCAP the eye-space normal from a
// matcap. The blend defines (reflect.frag) decide what else the fragment shader needs.

#if defined(SPHERE) || defined(CUBE_EYE) || defined(MATCAP)
#define EYE_SPACE
#endif
// neither the view direction nor the normal is needed per pixel
#if defined(PBR) || defined(PBR_MATTE)
#define MATERIAL_MODEL
#endif
#if defined(MATTE) || (defined(PER_VERTEX) && !defined(FRESNEL) && !defined(MATCAP) && !defined(MATERIAL_MODEL) && !defined(LOCAL_PROBES))
#define NO_FRAME
#endif
#if defined(PER_VERTEX) && !defined(MATCAP) && !defined(MATTE) && !defined(MATERIAL_MODEL)
#define REFLECT_PER_VERTEX
#endif

layout(location = 0) in vec3 vPos;
layout(location = 1) in vec3 vNormal;
layout(location = 2) in vec2 vTexCoord;

layout(set = 0, binding = 0) uniform Camera {
    mat4 ModelViewMatrix;   // eye from world (the meshes are in world space)
    mat4 pvmMatrix;         // clip from world
    mat4 NormalMatrix;      // inverse(transpose(mat3(ModelViewMatrix))), in a mat4
    mat4 ViewMatrix;
    mat4 ViewInverse;       // inverse(ViewMatrix), world from eye
    mat4 WorldFromClip;     // for the skybox
    vec4 CameraEye;
};

layout(location = 0) out vec2 tex_coord;
#ifndef NO_FRAME
// eye space: the position and the normal; world space: the position less the camera's (affine,
// so interpolated exactly) and the normal
layout(location = 1) out vec3 frame_view;
layout(location = 2) out vec3 frame_normal;
#endif
#ifdef REFLECT_PER_VERTEX
#ifdef SPHERE
layout(location = 3) out vec2 sphere_coord;
#else
layout(location = 3) out vec3 reflected;
#endif
#endif

void main() {
    gl_Position = pvmMatrix * vec4(vPos, 1.0);
    tex_coord = vTexCoord;
#ifdef EYE_SPACE
    vec3 view_v = vec3(ModelViewMatrix * vec4(vPos, 1.0));
    vec3 normal_v = mat3(NormalMatrix) * vNormal;
#else
    // the camera position from the view matrix, as the lecture's world-space shader has it
    vec3 CameraPosition = -ViewMatrix[3].xyz * mat3(ViewMatrix);
    vec3 view_v = vPos - CameraPosition;
    vec3 normal_v = vNormal;
#endif
#ifndef NO_FRAME
    frame_view = view_v;
    frame_normal = normal_v;
#endif
#ifdef REFLECT_PER_VERTEX
    vec3 e = normalize(view_v);
    vec3 n = normalize(normal_v);
    vec3 r = reflect(e, n);
#ifdef SPHERE
    // sphere mapping: the seed's vertex shader
    float m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
    sphere_coord.s = r.x / m + 0.5;
    sphere_coord.t = r.y / m + 0.5;
#elif defined(CUBE_EYE)
    // cube mapping, the seed's first shader: the reflection in eye coordinates, then turned
    // to world coordinates
    reflected = vec3(ViewInverse * vec4(r, 0.0));
#else
    // cube mapping (and direct) in world space
    reflected = r;
#endif
#endif
}
