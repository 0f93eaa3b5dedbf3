#!/usr/bin/env python3
"""The lecture's GLSL shaders on Mesa llvmpipe (OpenGL on the CPU), headless through EGL.

    scripts/bench/.venv/bin/python scripts/bench/render_llvmpipe.py [--warmup 5] [--frames 30]
        [--json scripts/bench/results/render_llvmpipe.json] [--png-dir scripts/bench/out/llvmpipe]

The frame mirrorball's `render --mesh sphere:158 --size 1024x1024 --spp 1 --eye 0,0,3.2
--target 0,0,0 --fov 40` draws: the same UV sphere (158 rings x 316 segments, 99,224 triangles,
built exactly as crates/scene/src/primitives.rs builds it: unit radius, normals = positions,
uvs), the same camera, a 1024x1024 RGBA8 framebuffer with a 24-bit depth buffer.

Three shader pairs, the seed's (shared/seeds/000_...) ported to GLSL 330 core with the
fewest changes (`gl_FragColor` -> an `out vec4`, `texture2D`/`textureCube` -> `texture`,
`textureCube(...)` -> `.rgb` where a vec3 is assigned, `vNormal` -> `vNormal.xyz` for mat3 *):
  sphere-per-vertex  the seed's sphere-mapping vertex + pixel shaders as they are: reflection
                     and (s, t) per vertex, `color + env*0.4` per pixel;
  cube-per-pixel     the seed's world-space variant of the cube-mapping shaders ("compute the
                     reflection in world space ... a camera world position uniform"), with
                     the reflect() moved to the fragment shader: the vertex shader passes the
                     world position and world normal; `mix(base, cube, 0.8)`;
  sphere-per-pixel   the sphere-mapping shaders with e, n, reflect and (s, t) moved to the
                     fragment shader (eye-space position and normal interpolated).
Textures: colorMap 512x512 RGBA8 (a checker), envMap a 512x512 RGBA8 sphere map (a
gradient with noise), cubeMap six 512x512 RGBA8 faces (gradients with noise); bilinear, no
mipmaps, clamp to edge; uploaded once before timing.

Each frame: clear colour + depth, draw the sphere (one glDrawElements), ctx.finish() (glFinish:
llvmpipe's rasterizer threads complete the frame before the clock stops). --warmup frames
first, then --frames timed frames; the median is the figure. Back faces are culled
(GL_CULL_FACE, the sphere is closed and wound counter-clockwise seen from outside); the
frames are timed again without culling as an extra row.
"""
import argparse
import importlib.metadata as md
import json
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np

RINGS = 158
SIZE = 1024
EYE = (0.0, 0.0, 3.2)
TARGET = (0.0, 0.0, 0.0)
FOV = 40.0
TEX = 512

# --------------------------------------------------------------------------- shaders
# (a) the seed's sphere-mapping shaders, per vertex
SPHERE_VERTEX_VS = """
#version 330 core
in vec4 vPos, vNormal, vTexCoord;
out vec2 tex_coord, sphere_coord;
uniform mat4 ModelViewMatrix, pvmMatrix;
uniform mat3 NormalMatrix; // inverse(transpose(mat3(ModelViewMatrix)))

void main() {
    gl_Position = pvmMatrix * vPos; /* Vertex Position to Clip Space */
    tex_coord = vTexCoord.st;
    vec3 e = normalize( vec3(ModelViewMatrix * vPos) );
    vec3 n = normalize( NormalMatrix * vNormal.xyz );
    vec3 r = reflect( e, n );
    float m = 2.0 * sqrt( r.x*r.x + r.y*r.y + (r.z+1.0)*(r.z+1.0) );
    sphere_coord.s = r.x/m + 0.5;
    sphere_coord.t = r.y/m + 0.5;
}
"""
SPHERE_VERTEX_FS = """
#version 330 core
in vec2 tex_coord, sphere_coord;
uniform sampler2D colorMap, envMap;
out vec4 fragColor;
void main (void) {
    vec4 color = texture( colorMap, tex_coord.st);
    vec4 env = texture( envMap, sphere_coord.st);
    fragColor = color + env*0.4;
}
"""

# (b) the seed's cube-mapping shaders, world-space variant, reflection per fragment
CUBE_PIXEL_VS = """
#version 330 core
in vec4 vPos, vNormal, vTexCoord;
out vec2 tex_coord;
out vec3 wPos, wNormal;
uniform mat4 ModelMatrix, pvmMatrix;

void main() {
    gl_Position = pvmMatrix * vPos; /* Vertex Position to Clip Space */
    tex_coord = vTexCoord.st;
    /* Both E and N in World Coordinates so we use only the uniform ModelMatrix */
    wPos = vec3(ModelMatrix * vPos);
    wNormal = inverse(transpose(mat3(ModelMatrix))) * vNormal.xyz;
}
"""
CUBE_PIXEL_FS = """
#version 330 core
in vec2 tex_coord;
in vec3 wPos, wNormal;
uniform vec3 CameraPosition; // world coordinates
uniform samplerCube cubeMap;
uniform sampler2D colorMap;
const float reflect_factor = 0.8;
out vec4 fragColor;

void main (void) {
    vec3 E = normalize(wPos - CameraPosition);
    vec3 N = normalize(wNormal);
    vec3 wReflected = reflect(E, N);
    // Perform a simple 2D texture look up.
    vec3 base_color = texture(colorMap, tex_coord).rgb;

    // Perform a cube map look up.
    vec3 cube_color = texture(cubeMap, wReflected).rgb;

    // Write the final pixel.
    fragColor = vec4( mix(base_color, cube_color, reflect_factor), 1.0);
}
"""

# (c) sphere mapping with e, n, reflect and (s, t) per fragment
SPHERE_PIXEL_VS = """
#version 330 core
in vec4 vPos, vNormal, vTexCoord;
out vec2 tex_coord;
out vec3 ePos, eNormal;
uniform mat4 ModelViewMatrix, pvmMatrix;
uniform mat3 NormalMatrix; // inverse(transpose(mat3(ModelViewMatrix)))

void main() {
    gl_Position = pvmMatrix * vPos; /* Vertex Position to Clip Space */
    tex_coord = vTexCoord.st;
    ePos = vec3(ModelViewMatrix * vPos);
    eNormal = NormalMatrix * vNormal.xyz;
}
"""
SPHERE_PIXEL_FS = """
#version 330 core
in vec2 tex_coord;
in vec3 ePos, eNormal;
uniform sampler2D colorMap, envMap;
out vec4 fragColor;
void main (void) {
    vec3 e = normalize( ePos );
    vec3 n = normalize( eNormal );
    vec3 r = reflect( e, n );
    float m = 2.0 * sqrt( r.x*r.x + r.y*r.y + (r.z+1.0)*(r.z+1.0) );
    vec2 sphere_coord = vec2(r.x/m + 0.5, r.y/m + 0.5);
    vec4 color = texture( colorMap, tex_coord.st);
    vec4 env = texture( envMap, sphere_coord.st);
    fragColor = color + env*0.4;
}
"""

MODES = [
    # name, vertex shader, fragment shader, mirrorball flags of the same frame
    ("sphere-per-vertex", SPHERE_VERTEX_VS, SPHERE_VERTEX_FS, "--mapping sphere --per-vertex"),
    ("sphere-per-pixel", SPHERE_PIXEL_VS, SPHERE_PIXEL_FS, "--mapping sphere"),
    ("cube-per-pixel", CUBE_PIXEL_VS, CUBE_PIXEL_FS, "--mapping cube"),
]


# --------------------------------------------------------------------------- geometry
def uv_sphere(rings):
    """crates/scene/src/primitives.rs `sphere(rings)`: (rings+1) x (2 rings + 1) vertices,
    poles pinned to +-Y, triangles [a, d, b] (not on the top ring) and [d, c, b] (not on the
    bottom ring)."""
    around = 2 * rings
    cols = around + 1
    i = np.arange(rings + 1, dtype=np.float32)[:, None]
    j = np.arange(around + 1, dtype=np.float32)[None, :]
    u = np.broadcast_to(j / around, (rings + 1, cols))
    v = np.broadcast_to(i / rings, (rings + 1, cols))
    phi = 2.0 * np.pi * (u - 0.5)
    theta = np.pi * v
    p = np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)], -1)
    p = p / np.linalg.norm(p, axis=-1, keepdims=True)
    p[0] = (0.0, 1.0, 0.0)
    p[rings] = (0.0, -1.0, 0.0)
    pos = p.reshape(-1, 3).astype(np.float32)
    uv = np.stack([u, v], -1).reshape(-1, 2).astype(np.float32)
    ii, jj = np.meshgrid(np.arange(rings), np.arange(around), indexing="ij")
    a = ii * cols + jj  # (i, j)
    b = a + cols  # (i + 1, j): one ring down
    c = b + 1  # (i + 1, j + 1)
    d = a + 1  # (i, j + 1): one segment on
    # per quad, in mirrorball's order: [a, d, b] (not on the top ring), [d, c, b] (not on the
    # bottom ring)
    quads = np.stack([np.stack([a, d, b], -1), np.stack([d, c, b], -1)], 2)  # (rings, around, 2, 3)
    keep = np.stack([ii != 0, ii != rings - 1], 2)
    idx = quads[keep]
    return pos, pos.copy(), uv, idx.astype(np.uint32)


def look_at(eye, target, up=(0.0, 1.0, 0.0)):
    eye, target, up = (np.asarray(x, np.float64) for x in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.identity(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fovy_deg, aspect, near, far):
    f = 1.0 / np.tan(np.radians(fovy_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def gl_mat(m):
    """Row-major numpy matrix -> the column-major bytes GL expects."""
    return np.ascontiguousarray(np.asarray(m, np.float32).T).tobytes()


# --------------------------------------------------------------------------- textures
def textures(rng):
    n = TEX
    y, x = np.mgrid[0:n, 0:n].astype(np.float32) / (n - 1)
    checker = ((np.floor(x * 8) + np.floor(y * 8)) % 2).astype(np.float32)
    color = np.stack([0.2 + 0.5 * checker, 0.2 + 0.3 * checker, 0.2 * np.ones_like(x),
                      np.ones_like(x)], -1)

    def noisy(img):
        img = img + rng.uniform(-0.05, 0.05, img.shape).astype(np.float32)
        return (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)

    sphere = np.stack([x, y, 1.0 - 0.5 * (x + y), np.ones_like(x)], -1)
    faces = []
    for k in range(6):
        tint = np.array([(k & 1) * 0.5, ((k >> 1) & 1) * 0.5, (k >> 2) * 0.5], np.float32)
        faces.append(np.concatenate([0.25 + 0.5 * np.stack([x, y, 1 - x], -1) * 0.5 + tint * 0.5,
                                     np.ones_like(x)[..., None]], -1))
    return noisy(color), noisy(sphere), [noisy(f) for f in faces]


# --------------------------------------------------------------------------- main
def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--json", default=None, help="write the results here")
    ap.add_argument("--write-color-map", default=None,
                    help="save the base colour texture as this PNG (for mirrorball's --texture)")
    ap.add_argument("--png-dir", default=None, help="save one frame of each mode as PNG")
    ap.add_argument("--no-extra", action="store_true", help="skip the timing without culling")
    ap.add_argument("--hdr", action="store_true",
                    help="32-bit float environment textures and colour buffer (as an HDR "
                         "renderer draws; mirrorball --gpu's formats) instead of RGBA8; the "
                         "base colour texture stays RGBA8")
    args = ap.parse_args()

    # Mesa's software rasterizer even where a GPU driver is installed
    os.environ.setdefault("LIBGL_ALWAYS_SOFTWARE", "1")
    os.environ.setdefault("GALLIUM_DRIVER", "llvmpipe")
    import moderngl

    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    info = {k: ctx.info[k] for k in ("GL_VENDOR", "GL_RENDERER", "GL_VERSION")}
    if "llvmpipe" not in info["GL_RENDERER"]:
        print("renderer is not llvmpipe: %s" % info["GL_RENDERER"], file=sys.stderr)
        sys.exit(1)

    pos, nrm, uv, idx = uv_sphere(RINGS)
    # counter-clockwise seen from outside?
    p0, p1, p2 = (pos[idx[:, k]] for k in range(3))
    ccw = np.einsum("ij,ij->i", np.cross(p1 - p0, p2 - p0), p0 + p1 + p2)
    if not (ccw >= -1e-9).all():
        print("warning: %d triangles are wound clockwise" % int((ccw < -1e-9).sum()), file=sys.stderr)

    vbo = ctx.buffer(np.concatenate([pos, nrm, uv], 1).astype(np.float32).tobytes())
    ibo = ctx.buffer(idx.tobytes())

    rng = np.random.default_rng(1)
    color_img, sphere_img, cube_imgs = textures(rng)
    if args.write_color_map:
        from PIL import Image

        Image.fromarray(color_img[..., :3]).save(args.write_color_map)
    if args.hdr:
        # the same texels as 32-bit floats (values in [0, 1] here; the format is what counts)
        def h(img):
            return img.astype(np.float32) / 255.0

        sphere_img, cube_imgs = h(sphere_img), [h(f) for f in cube_imgs]
    dtype = "f4" if args.hdr else "f1"
    color_tex = ctx.texture((TEX, TEX), 4, color_img.tobytes())
    sphere_tex = ctx.texture((TEX, TEX), 4, sphere_img.tobytes(), dtype=dtype)
    cube_tex = ctx.texture_cube((TEX, TEX), 4, b"".join(f.tobytes() for f in cube_imgs),
                                dtype=dtype)
    for t in (color_tex, sphere_tex, cube_tex):
        t.filter = (moderngl.LINEAR, moderngl.LINEAR)
    color_tex.repeat_x = color_tex.repeat_y = True
    sphere_tex.repeat_x = sphere_tex.repeat_y = False
    cube_tex.repeat_x = cube_tex.repeat_y = cube_tex.repeat_z = False  # GL_CLAMP_TO_EDGE
    color_tex.use(0)
    sphere_tex.use(1)
    cube_tex.use(2)

    fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((SIZE, SIZE), 4, dtype=dtype)],
                          depth_attachment=ctx.depth_renderbuffer((SIZE, SIZE)))
    fbo.use()
    ctx.viewport = (0, 0, SIZE, SIZE)
    ctx.front_face = "ccw"
    ctx.cull_face = "back"

    model = np.identity(4)
    view = look_at(EYE, TARGET)
    proj = perspective(FOV, 1.0, 0.1, 100.0)
    mv = view @ model
    normal = np.linalg.inv(mv[:3, :3]).T
    uniforms = {
        "ModelMatrix": gl_mat(model),
        "ViewMatrix": gl_mat(view),
        "ModelViewMatrix": gl_mat(mv),
        "pvmMatrix": gl_mat(proj @ mv),
        "NormalMatrix": gl_mat(normal),
        "CameraPosition": np.asarray(EYE, np.float32).tobytes(),
    }
    samplers = {"colorMap": 0, "envMap": 1, "cubeMap": 2}

    def frame(vao):
        fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        vao.render(moderngl.TRIANGLES)
        ctx.finish()

    results = []
    for cull in ([True] if args.no_extra else [True, False]):
        for name, vs, fs, mb_flags in MODES:
            prog = ctx.program(vertex_shader=vs, fragment_shader=fs)
            for k, v in uniforms.items():
                if k in prog:
                    prog[k].write(v)
            for k, v in samplers.items():
                if k in prog:
                    prog[k].value = v
            vao = ctx.vertex_array(prog, [(vbo, "3f 3f 2f", "vPos", "vNormal", "vTexCoord")],
                                   index_buffer=ibo, index_element_size=4)
            if cull:
                ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            else:
                ctx.disable(moderngl.CULL_FACE)
                ctx.enable(moderngl.DEPTH_TEST)
            for _ in range(args.warmup):
                frame(vao)
            times = []
            for _ in range(args.frames):
                t0 = time.perf_counter()
                frame(vao)
                times.append((time.perf_counter() - t0) * 1e3)
            px = np.frombuffer(fbo.read(components=4), np.uint8).reshape(SIZE, SIZE, 4)
            covered = int((px[..., :3].max(-1) > 0).sum())
            if args.png_dir and cull:
                from PIL import Image

                os.makedirs(args.png_dir, exist_ok=True)
                Image.fromarray(px[::-1, :, :3]).save(os.path.join(args.png_dir, name + ".png"))
            r = {
                "mode": name,
                "cull_back_faces": cull,
                "mirrorball_flags": mb_flags,
                "median_ms": statistics.median(times),
                "min_ms": min(times),
                "max_ms": max(times),
                "frames_ms": times,
                "covered_pixels": covered,
            }
            results.append(r)
            print("%-18s cull=%-5s median %7.2f ms  (min %.2f, max %.2f; %d px covered)"
                  % (name, cull, r["median_ms"], r["min_ms"], r["max_ms"], covered), flush=True)
            vao.release()
            prog.release()

    def ver(p):
        try:
            return md.version(p)
        except md.PackageNotFoundError:
            return None

    def deb(p):
        try:
            return subprocess.run(["dpkg-query", "-W", "-f=${Version}", p], capture_output=True,
                                  text=True).stdout or None
        except OSError:
            return None

    out = {
        "gl": info,
        "env": {k: os.environ.get(k) for k in ("LIBGL_ALWAYS_SOFTWARE", "GALLIUM_DRIVER")},
        "lp_num_threads": os.environ.get("LP_NUM_THREADS", "(unset: llvmpipe uses every CPU)"),
        "cpus": os.cpu_count(),
        "loadavg_end": open("/proc/loadavg").read().split()[:3],
        "python": platform.python_version(),
        "moderngl": ver("moderngl"),
        "glcontext": ver("glcontext"),
        "libgl1-mesa-dri": deb("libgl1-mesa-dri"),
        "libegl-mesa0": deb("libegl-mesa0"),
        "hdr": args.hdr,
        "frame": {"size": [SIZE, SIZE],
                  "format": ("RGBA32F" if args.hdr else "RGBA8") + " + depth24", "rings": RINGS,
                  "segments": 2 * RINGS, "triangles": int(idx.shape[0]),
                  "vertices": int(pos.shape[0]), "eye": EYE, "target": TARGET, "fov": FOV,
                  "textures": "colorMap 512x512 RGBA8, envMap 512x512 and cubeMap 6x512x512 %s; "
                              "bilinear, no mipmaps" % ("RGBA32F" if args.hdr else "RGBA8")},
        "warmup": args.warmup,
        "frames": args.frames,
        "results": results,
    }
    print()
    print("renderer: %s | %s" % (info["GL_RENDERER"], info["GL_VERSION"]))
    print("%d triangles, %dx%d, median of %d frames after %d warm-up" %
          (idx.shape[0], SIZE, SIZE, args.frames, args.warmup))
    print("| mode | back faces | median ms |")
    print("|---|---|---:|")
    for r in results:
        print("| %s | %s | %.1f |" % (r["mode"], "culled" if r["cull_back_faces"] else "drawn",
                                      r["median_ms"]))
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
        print("wrote", args.json)


if __name__ == "__main__":
    main()
