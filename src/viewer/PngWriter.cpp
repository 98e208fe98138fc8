#include "gisfluid/viewer/PngWriter.h"

#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>
#include <cerrno>
#include <cstring>
#include <vector>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/OutputFile.h"

namespace gisfluid::viewer {
namespace {

void put32(std::string& s, std::uint32_t v) {
    s.push_back(char(v >> 24));
    s.push_back(char(v >> 16));
    s.push_back(char(v >> 8));
    s.push_back(char(v));
}

void chunk(std::string& out, const char* type, const std::string& data) {
    put32(out, std::uint32_t(data.size()));
    std::string body(type, 4);
    body += data;
    out += body;
    put32(out, std::uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
}

}  // namespace

std::string encodePng(const unsigned char* rgba, int width, int height, bool bottomUp) {
    const std::size_t stride = std::size_t(width) * 3 + 1;
    std::vector<unsigned char> raw(stride * std::size_t(height));
    for (int y = 0; y < height; ++y) {
        const int src = bottomUp ? height - 1 - y : y;
        unsigned char* row = raw.data() + stride * std::size_t(y);
        row[0] = 0;  // filter: none
        const unsigned char* s = rgba + std::size_t(src) * std::size_t(width) * 4;
        for (int x = 0; x < width; ++x) {
            row[1 + 3 * x] = s[4 * x];
            row[2 + 3 * x] = s[4 * x + 1];
            row[3 + 3 * x] = s[4 * x + 2];
        }
    }
    uLongf zlen = compressBound(uLong(raw.size()));
    std::string z(zlen, '\0');
    if (compress2(reinterpret_cast<Bytef*>(&z[0]), &zlen, raw.data(), uLong(raw.size()), 6) != Z_OK)
        throw std::runtime_error("png: compression failed");
    z.resize(zlen);
    std::string out("\x89PNG\r\n\x1a\n", 8);
    std::string ihdr;
    put32(ihdr, std::uint32_t(width));
    put32(ihdr, std::uint32_t(height));
    ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bit, RGB, deflate, no filter, no interlace
    chunk(out, "IHDR", ihdr);
    chunk(out, "IDAT", z);
    chunk(out, "IEND", "");
    return out;
}

void writePng(const std::string& path, const unsigned char* rgba, int width, int height, bool bottomUp) {
    io::writeFileAtomically(path, encodePng(rgba, width, height, bottomUp));
}

}  // namespace gisfluid::viewer
