#version 450
// The HDR frame on the screen: exposure, then the same tone curves as mirrorball's PNG writer
// (clamp, Reinhard c / (1 + c), Narkowicz's ACES fit), then the exact sRGB curve unless the
// surface encodes sRGB itself.
layout(location = 0) in vec2 ndc;
layout(set = 0, binding = 0) uniform Present {
    vec4 settings;          // x: exposure scale 2^E, y: curve (0 none, 1 reinhard, 2 aces),
                            // z: 1 to apply the sRGB curve here
};
layout(set = 0, binding = 1) uniform texture2D frame;
layout(location = 0) out vec4 frag_color;

float curve(float c) {
    c = max(c, 0.0);
    if (settings.y > 1.5) {
        c = (c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14);
    } else if (settings.y > 0.5) {
        c = c / (1.0 + c);
    }
    return clamp(c, 0.0, 1.0);
}

float srgb(float c) {
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 c = texelFetch(frame, p, 0).rgb * settings.x;
    c = vec3(curve(c.r), curve(c.g), curve(c.b));
    if (settings.z > 0.5) {
        c = vec3(srgb(c.r), srgb(c.g), srgb(c.b));
    }
    frag_color = vec4(c, 1.0);
}
