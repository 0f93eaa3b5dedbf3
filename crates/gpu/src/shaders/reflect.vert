#version 450
// The lecture's vertex shaders, ported to GLSL 450. One source, compiled per variant: SPHERE
// (sphere mapping, the reflection in eye space), CUBE_EYE (cube mapping with the reflection
// computed in eye space and turned to world space) or neither (cube mapping in world space,
// the camera position taken from the view matrix); PER_VERTEX computes the reflection (and for
// sphere mapping the sphere map's (s, t)) here, as the seed does, instead of per pixel.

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
#if defined(SPHERE) || defined(CUBE_EYE) || defined(MATCAP)
layout(location = 1) out vec3 eye_pos;
layout(location = 2) out vec3 eye_normal;
#else
layout(location = 1) out vec3 world_pos;
layout(location = 2) out vec3 world_normal;
#endif
#if defined(PER_VERTEX) && !defined(MATCAP)
#ifdef SPHERE
layout(location = 3) out vec2 sphere_coord;
#else
layout(location = 3) out vec3 reflected;
#endif
#endif

void main() {
    gl_Position = pvmMatrix * vec4(vPos, 1.0);
    tex_coord = vTexCoord;
#if defined(SPHERE) || defined(CUBE_EYE) || defined(MATCAP)
    eye_pos = vec3(ModelViewMatrix * vec4(vPos, 1.0));
    eye_normal = mat3(NormalMatrix) * vNormal;
#else
    world_pos = vPos;
    world_normal = vNormal;
#endif
#if defined(PER_VERTEX) && !defined(MATCAP)
#ifdef SPHERE
    // sphere mapping: the seed's vertex shader
    vec3 e = normalize(eye_pos);
    vec3 n = normalize(eye_normal);
    vec3 r = reflect(e, n);
    float m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
    sphere_coord.s = r.x / m + 0.5;
    sphere_coord.t = r.y / m + 0.5;
#elif defined(CUBE_EYE)
    // cube mapping, the seed's first shader: the reflection in eye coordinates, then turned
    // to world coordinates
    vec3 e = normalize(eye_pos);
    vec3 n = normalize(eye_normal);
    reflected = vec3(ViewInverse * vec4(reflect(e, n), 0.0));
#else
    // cube mapping in world space: camera position from the view matrix
    vec3 CameraPosition = -ViewMatrix[3].xyz * mat3(ViewMatrix);
    vec3 E = normalize(vPos - CameraPosition);
    vec3 N = normalize(vNormal);
    reflected = reflect(E, N);
#endif
#endif
}
