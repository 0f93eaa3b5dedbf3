// Loads the specular.ktx2 that `mirrorball prefilter --preset three` writes as a three.js
// environment that is already prefiltered: three.js uses a cube texture flagged
// `isPMREMTexture` as it is, without running its own PMREM pass on it.
//
//   import { loadMirrorballPMREM } from './mirrorball_pmrem.js';
//   scene.environment = await loadMirrorballPMREM('specular.ktx2');
//
// The file is a KTX2 cube map (RGBA16F or RGBA32F, no supercompression) with one level per
// roughness on three.js's own schedule: faces halving from the first level down to 8 x 8,
// level k of n holding perceptual roughness 1 - sqrt(1 - k / (n - 1)). The faces are mirrored
// in x, the way three.js samples every cube texture it did not render itself.
import {
  CompressedCubeTexture,
  CubeReflectionMapping,
  FloatType,
  HalfFloatType,
  LinearFilter,
  LinearMipmapLinearFilter,
  LinearSRGBColorSpace,
  RGBAFormat,
} from 'three';

const MAGIC = [0xab, 0x4b, 0x54, 0x58, 0x20, 0x32, 0x30, 0xbb, 0x0d, 0x0a, 0x1a, 0x0a];
const VK_R16G16B16A16_SFLOAT = 97;
const VK_R32G32B32A32_SFLOAT = 109;

/** Builds the texture from the bytes of the file (an ArrayBuffer). */
export function parseMirrorballPMREM(buffer) {
  const bytes = new Uint8Array(buffer);
  if (bytes.length < 80 || MAGIC.some((b, i) => bytes[i] !== b)) {
    throw new Error('not a KTX2 file');
  }
  const view = new DataView(buffer);
  const u32 = (at) => view.getUint32(at, true);
  const u64 = (at) => Number(view.getBigUint64(at, true));
  const vkFormat = u32(12);
  const [width, height, faces, levels, scheme] = [u32(20), u32(24), u32(36), u32(40), u32(44)];
  const half = vkFormat === VK_R16G16B16A16_SFLOAT;
  if (!half && vkFormat !== VK_R32G32B32A32_SFLOAT) {
    throw new Error(`texel format ${vkFormat}: expected RGBA16F (97) or RGBA32F (109)`);
  }
  if (faces !== 6 || width !== height || scheme !== 0 || levels < 1) {
    throw new Error('expected an uncompressed cube map with square faces');
  }
  if (80 + 24 * levels > bytes.length) throw new Error('level index past the end of the file');
  const texel = half ? 8 : 16;
  const images = Array.from({ length: 6 }, () => ({ width, height, mipmaps: [] }));
  for (let level = 0; level < levels; level++) {
    const at = 80 + 24 * level;
    const [offset, length] = [u64(at), u64(at + 8)];
    const size = Math.max(1, width >> level);
    const face = size * size * texel;
    if (length !== 6 * face || offset + length > bytes.length) {
      throw new Error(`level ${level}: ${length} bytes where 6 faces of ${size} x ${size} need ${6 * face}`);
    }
    for (let f = 0; f < 6; f++) {
      const start = offset + f * face;
      const data = half
        ? new Uint16Array(buffer.slice(start, start + face))
        : new Float32Array(buffer.slice(start, start + face));
      images[f].mipmaps.push({ data, width: size, height: size });
    }
  }
  const texture = new CompressedCubeTexture(images, RGBAFormat, half ? HalfFloatType : FloatType);
  texture.mapping = CubeReflectionMapping;
  texture.colorSpace = LinearSRGBColorSpace;
  texture.minFilter = LinearMipmapLinearFilter;
  texture.magFilter = LinearFilter;
  texture.generateMipmaps = false;
  texture.isPMREMTexture = true;
  texture.name = 'mirrorball PMREM';
  texture.needsUpdate = true;
  return texture;
}

/** Fetches `url` and builds the texture. */
export async function loadMirrorballPMREM(url) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: ${response.status} ${response.statusText}`);
  return parseMirrorballPMREM(await response.arrayBuffer());
}
