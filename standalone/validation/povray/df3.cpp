#include "validation/povray/df3.hpp"

#include "pyre/core/error.hpp"
#include "pyre/core/output_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace pyre::povray {

namespace {

void put_be16(std::vector<unsigned char>& out, std::size_t at, std::uint16_t v) {
    out[at] = static_cast<unsigned char>(v >> 8);
    out[at + 1] = static_cast<unsigned char>(v & 0xff);
}

std::uint16_t get_be16(const unsigned char* p) {
    return static_cast<std::uint16_t>((unsigned(p[0]) << 8) | unsigned(p[1]));
}

}  // namespace

double write_df3_padded(const std::string& path, const std::vector<float>& values, int nx, int ny,
                        int nz) {
    const std::size_t n = std::size_t(nx) * ny * nz;
    if (nx < 1 || ny < 1 || nz < 1 || values.size() != n || nx + 2 > 65535 || ny + 2 > 65535 ||
        nz + 2 > 65535)
        throw Error(ErrorKind::InvalidArgument,
                    path + ": df3 field size does not match its values or exceeds 65533");
    double max_value = 0.0;
    for (float v : values) {
        if (!std::isfinite(v) || v < 0.0f)
            throw Error(ErrorKind::Numerical,
                        path + ": df3 fields must be finite and >= 0 (found " + std::to_string(v) +
                            ")");
        max_value = std::max(max_value, double(v));
    }
    const int px = nx + 2, py = ny + 2, pz = nz + 2;
    std::vector<unsigned char> bytes(6 + 2 * std::size_t(px) * py * pz);
    put_be16(bytes, 0, std::uint16_t(px));
    put_be16(bytes, 2, std::uint16_t(py));
    put_be16(bytes, 4, std::uint16_t(pz));
    const double to_sample = max_value > 0.0 ? 65535.0 / max_value : 0.0;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < pz; ++k) {
        const int sk = std::clamp(k - 1, 0, nz - 1);
        for (int j = 0; j < py; ++j) {
            const int sj = std::clamp(j - 1, 0, ny - 1);
            for (int i = 0; i < px; ++i) {
                const int si = std::clamp(i - 1, 0, nx - 1);
                const double v = values[std::size_t(si) + std::size_t(nx) * (sj + std::size_t(ny) * sk)];
                const long s = std::lround(v * to_sample);
                put_be16(bytes, 6 + 2 * (std::size_t(i) + std::size_t(px) * (j + std::size_t(py) * k)),
                         std::uint16_t(std::clamp(s, 0L, 65535L)));
            }
        }
    }
    write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    return max_value;
}

Df3Data read_df3(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorKind::InputFile, path + ": cannot open the df3 file");
    std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>());
    if (bytes.size() < 6) throw Error(ErrorKind::InputFile, path + ": df3 file shorter than its header");
    Df3Data d;
    d.nx = get_be16(&bytes[0]);
    d.ny = get_be16(&bytes[2]);
    d.nz = get_be16(&bytes[4]);
    const std::size_t n = std::size_t(d.nx) * d.ny * d.nz;
    if (bytes.size() != 6 + 2 * n)
        throw Error(ErrorKind::InputFile, path + ": df3 size " + std::to_string(bytes.size()) +
                                              " bytes is not a 16-bit field of its header's size");
    d.samples.resize(n);
    for (std::size_t i = 0; i < n; ++i) d.samples[i] = get_be16(&bytes[6 + 2 * i]);
    return d;
}

}  // namespace pyre::povray
