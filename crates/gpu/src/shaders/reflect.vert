#version 450
// The lecture's vertex shaders, ported to GLSL 450: sphere mapping computes the reflection in
// eye space and the sphere map's (s, t) per vertex; cube mapping computes the reflection in
// world space, with the camera position taken from the view matrix.

layout(location = 0) in vec3 vPos;
layout(location = 1) in vec3 vNormal;
layout(location = 2) in vec2 vTexCoord;

layout(set = 0, binding = 0) uniform Camera {
    mat4 ModelViewMatrix;   // eye from world (the meshes are in world space)
    mat4 pvmMatrix;         // clip from world
    mat4 NormalMatrix;      // inverse(transpose(mat3(ModelViewMatrix))), in a mat4
    mat4 ViewMatrix;
    mat4 WorldFromClip;     // for the skybox
    vec4 CameraEye;
    vec4 mode;              // x: mapping (0 sphere, 1 cube in world space, 2 cube via eye
                            // space), y: per vertex
};

layout(location = 0) out vec2 tex_coord;
layout(location = 1) out vec2 sphere_coord;
layout(location = 2) out vec3 reflected;
layout(location = 3) out vec3 eye_pos;
layout(location = 4) out vec3 eye_normal;
layout(location = 5) out vec3 world_pos;
layout(location = 6) out vec3 world_normal;

void main() {
    gl_Position = pvmMatrix * vec4(vPos, 1.0);
    tex_coord = vTexCoord;
    eye_pos = vec3(ModelViewMatrix * vec4(vPos, 1.0));
    eye_normal = mat3(NormalMatrix) * vNormal;
    world_pos = vPos;
    world_normal = vNormal;
    if (mode.x < 0.5) {
        // sphere mapping, per vertex: the seed's shader
        vec3 e = normalize(eye_pos);
        vec3 n = normalize(eye_normal);
        vec3 r = reflect(e, n);
        float m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
        sphere_coord.s = r.x / m + 0.5;
        sphere_coord.t = r.y / m + 0.5;
        reflected = r;
    } else if (mode.x > 1.5) {
        // cube mapping, the seed's first shader: the reflection in eye coordinates, then
        // turned to world coordinates
        vec3 e = normalize(eye_pos);
        vec3 n = normalize(eye_normal);
        reflected = reflect(e, n);
        reflected = vec3(inverse(ViewMatrix) * vec4(reflected, 0.0));
        sphere_coord = vec2(0.0);
    } else {
        // cube mapping in world space: camera position from the view matrix
        vec3 CameraPosition = -ViewMatrix[3].xyz * mat3(ViewMatrix);
        vec3 E = normalize(vPos - CameraPosition);
        vec3 N = normalize(vNormal);
        reflected = reflect(E, N);
        sphere_coord = vec2(0.0);
    }
}
