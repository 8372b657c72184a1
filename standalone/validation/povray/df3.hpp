#pragma once
// POV-Ray density files (df3): a 6-byte header of three big-endian uint16 sizes
// (nx, ny, nz), then big-endian unsigned samples, x fastest, then y, then z. POV infers
// the sample width (1, 2 or 4 bytes) from the file size and reads v / type max.
#include <cstdint>
#include <string>
#include <vector>

namespace pyre::povray {

// A df3 file as stored: sizes and 16-bit samples, x fastest.
struct Df3Data {
    int nx = 0, ny = 0, nz = 0;
    std::vector<std::uint16_t> samples;
    std::uint16_t at(int i, int j, int k) const {
        return samples[std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k)];
    }
};

// Writes `values` (nx·ny·nz, x fastest, ≥ 0) as a 16-bit df3 of size (nx+2, ny+2, nz+2):
// one voxel of edge padding on every side (clamp-to-edge), each sample
// round(65535 · v / max). Returns max (the scale POV's media keyword must carry); an
// all-zero field is written as zeros and returns 0. Written atomically (temporary name,
// renamed when complete); throws pyre::Error naming the path on failure or on a
// negative or non-finite value.
double write_df3_padded(const std::string& path, const std::vector<float>& values, int nx, int ny,
                        int nz);

// Reads a 16-bit df3 file; throws pyre::Error(InputFile) when it is malformed.
Df3Data read_df3(const std::string& path);

}  // namespace pyre::povray
