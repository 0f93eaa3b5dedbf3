// Reads KTX1 files with Filament's own reader (image::KtxBundle, libfilament-dev 1.9) and
// prints what Filament's loader (image::ktx::createTexture, KtxUtility.h) would make of each:
// the sampler, texture format, pixel type, levels, every level's face size, whether the six
// faces of a level lie one after another (createTexture uploads them as one buffer with
// FaceOffsets), each face's first texel as a hex word, and the `sh` metadata as
// IndirectLight::Builder::irradiance() takes it. Exits 1 when a file is refused.
//
//   g++ -std=c++17 -I/usr/include/filament-1.9 filament_ktx.cpp -lfilament_image \
//       -lfilament_utils -o filament_ktx && ./filament_ktx FILE.ktx...
#include <image/KtxBundle.h>
#include <image/KtxUtility.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

int main(int argc, char** argv) {
    int status = 0;
    for (int a = 1; a < argc; ++a) {
        std::ifstream in(argv[a], std::ios::binary);
        std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
        if (bytes.size() < 64) {
            std::printf("%s: refused: %zu bytes\n", argv[a], bytes.size());
            status = 1;
            continue;
        }
        image::KtxBundle ktx(bytes.data(), uint32_t(bytes.size()));
        const auto& info = ktx.getInfo();
        std::printf("%s: %s, format %u, type %u, data format %u, %ux%u, %u levels\n", argv[a],
                ktx.isCubemap() ? "cubemap" : "2d",
                unsigned(image::ktx::toTextureFormat(info)),
                unsigned(image::ktx::toPixelDataType(info)),
                unsigned(image::ktx::toPixelDataFormat(info)), info.pixelWidth,
                info.pixelHeight, ktx.getNumMipLevels());
        const uint32_t faces = ktx.isCubemap() ? 6 : 1;
        for (uint32_t level = 0; level < ktx.getNumMipLevels(); ++level) {
            uint8_t* first = nullptr;
            uint32_t size = 0;
            if (!ktx.getBlob({level, 0, 0}, &first, &size)) {
                std::printf("  level %u: no blob\n", level);
                status = 1;
                continue;
            }
            bool contiguous = true;
            std::printf("  level %u: %u bytes a face, first texels", level, size);
            for (uint32_t f = 0; f < faces; ++f) {
                uint8_t* data = nullptr;
                uint32_t fsize = 0;
                ktx.getBlob({level, 0, f}, &data, &fsize);
                contiguous = contiguous && fsize == size && data == first + f * size;
                uint32_t word = 0;
                std::memcpy(&word, data, sizeof word);
                std::printf(" %08x", word);
            }
            std::printf(", faces %s\n", contiguous ? "contiguous" : "APART");
            if (!contiguous) status = 1;
        }
        filament::math::float3 sh[9];
        if (ktx.getSphericalHarmonics(sh)) {
            std::printf("  sh");
            for (const auto& c : sh) std::printf(" %.6g %.6g %.6g", c.x, c.y, c.z);
            std::printf("\n");
        }
    }
    return status;
}
