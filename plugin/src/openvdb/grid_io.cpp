#include "pyre/openvdb/grid_io.hpp"

#include "pyre/core/page_memory.hpp"
#include "medium/medium_source.hpp"
#include "io/vdb_probe.hpp"
#include "io/vdb_decoder.hpp"
#include "openvdb/vdb_reader.hpp"
#include "pyre/core/error.hpp"

#include <openvdb/io/Archive.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>

namespace fs = std::filesystem;

namespace pyre {

void initialize_vdb() {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

openvdb::GridBase::Ptr VdbFile::find(const std::string& name) const {
    for (const auto& grid : grids)
        if (grid->getName() == name) return grid;
    return nullptr;
}

bool VdbFile::has_grid(const std::string& name) const {
    if (listing.empty()) return find(name) != nullptr;
    for (const auto& [grid_name, type] : listing)
        if (grid_name == name) return true;
    return false;
}

std::string VdbFile::describe_grids() const {
    if (!listing.empty()) return detail::describe_grid_list(listing);
    std::vector<std::pair<std::string, std::string>> read;
    for (const auto& grid : grids) read.emplace_back(grid->getName(), grid->valueType());
    return detail::describe_grid_list(read);
}

namespace {
// Walks the grid descriptors of a VDB file (format >= 222, with grid offsets) and
// checks that every grid's data lies inside the file: OpenVDB itself may read past
// the end of a truncated file into garbage sizes. Throws naming the grid and offsets.
void check_vdb_layout(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    in.seekg(0, std::ios::end);
    const std::int64_t size = static_cast<std::int64_t>(in.tellg());
    in.seekg(0);
    const auto fail = [&](const std::string& why) {
        throw Error(ErrorKind::InputFile, path + ": truncated or corrupt VDB file (" + why + ")");
    };
    const auto read = [&](void* dst, std::int64_t n) {
        if (n < 0 || static_cast<std::int64_t>(in.tellg()) + n > size) fail("header runs past the end of the file");
        in.read(static_cast<char*>(dst), n);
    };
    const auto u32 = [&]() { std::uint32_t v = 0; read(&v, 4); return v; };
    const auto skip_string = [&]() {
        const std::uint32_t n = u32();
        std::string s(n, '\0');
        read(s.data(), n);
        return s;
    };
    std::int64_t magic = 0;
    read(&magic, 8);
    const std::uint32_t version = u32();
    if (version < 222) return;  // older layouts: leave it to OpenVDB
    u32();                      // library major
    u32();                      // library minor
    char has_offsets = 0;
    read(&has_offsets, 1);
    if (!has_offsets) return;
    char uuid[36];
    read(uuid, 36);
    const std::uint32_t meta_count = u32();
    for (std::uint32_t i = 0; i < meta_count; ++i) {
        skip_string();  // name
        skip_string();  // type
        const std::uint32_t n = u32();
        in.seekg(n, std::ios::cur);
        if (static_cast<std::int64_t>(in.tellg()) > size || !in) fail("file metadata runs past the end of the file");
    }
    const std::uint32_t grid_count = u32();
    for (std::uint32_t i = 0; i < grid_count; ++i) {
        const std::string name = skip_string();
        skip_string();  // grid type
        skip_string();  // instance parent
        std::int64_t grid_pos = 0, block_pos = 0, end_pos = 0;
        read(&grid_pos, 8);
        read(&block_pos, 8);
        read(&end_pos, 8);
        // An instanced grid (one sharing another's tree) stores no blocks of its own,
        // so only the end of each grid is checked against the file's size.
        if (grid_pos < 0 || grid_pos > end_pos || block_pos > end_pos || end_pos > size)
            fail("grid '" + name + "' ends at byte " + std::to_string(end_pos) + " but the file has " +
                 std::to_string(size) + " bytes");
        in.seekg(end_pos);
    }
}
}  // namespace

namespace {
// Every grid OpenVDB is about to read, decoded in full by pyre first (VdbDecoder::verify):
// OpenVDB trusts the sizes in a file's blocks, and a corrupt one makes it write past its
// buffers. Throws Error(InputFile) naming the file, the grid and the reason.
void vet_with_pyre_decoder(const std::string& path, const GridSelector& select) {
    const auto refuse = [&](const std::string& why) {
        throw Error(ErrorKind::InputFile, path + ": " + why);
    };
    std::unique_ptr<detail::VdbDecoder> decoder;
    try {
        decoder = std::make_unique<detail::VdbDecoder>(path);
    } catch (const detail::VdbUnsupported& e) {
        refuse(std::string("cannot be checked before reading: ") + e.what() +
               "; pyre reads only what it can check (OpenVDB 3 and later files written with grid offsets)");
    } catch (const std::exception& e) {
        refuse(std::string("truncated or corrupt VDB file (") + e.what() + ")");
    }
    std::vector<std::string> names;
    for (const auto& g : decoder->grids()) names.push_back(g.name);
    const std::vector<std::string> chosen = select ? select(names) : names;
    for (const auto& g : decoder->grids()) {
        if (std::find(chosen.begin(), chosen.end(), g.name) == chosen.end()) continue;
        try {
            decoder->verify(g);
        } catch (const detail::VdbUnsupported& e) {
            refuse(std::string("cannot be checked before reading: ") + e.what());
        } catch (const std::exception& e) {
            refuse(std::string("truncated or corrupt VDB file (") + e.what() + ")");
        }
    }
}
}  // namespace

VdbFile read_vdb(const std::string& path, const VdbReadOptions& options) {
    initialize_vdb();
    detail::require_vdb_file(path);
    check_vdb_layout(path);
    if (options.check_first) vet_with_pyre_decoder(path, options.select);
    VdbFile result;
    result.path = path;
    try {
        detail::VdbReadPlan plan;
        plan.select = options.select;
        std::optional<detail::HeapReservation> heap;
        if (options.huge_page_heap)
            plan.before_trees = [&](std::size_t tree_bytes) {
                heap.emplace(tree_bytes + tree_bytes / 8, tree_bytes);
            };
        detail::VdbContents contents = detail::read_vdb_mapped(path, plan);
        result.metadata = std::move(contents.metadata);
        result.grids = std::move(contents.grids);
        result.listing = std::move(contents.listing);
    } catch (const std::exception& e) {
        throw Error(ErrorKind::InputFile,
                    path + ": truncated or corrupt VDB file (" + std::string(e.what()) + ")");
    }
    if (!result.metadata) result.metadata = std::make_shared<openvdb::MetaMap>();
    return result;
}

template <typename GridT>
static typename GridT::Ptr require_grid(const VdbFile& file, const std::string& name,
                                        const char* expected) {
    auto base = file.find(name);
    if (!base)
        throw Error(ErrorKind::InputFile, file.path + ": no grid named '" + name +
                                              "'; the file has " + file.describe_grids());
    auto grid = openvdb::gridPtrCast<GridT>(base);
    if (!grid)
        throw Error(ErrorKind::InputFile, file.path + ": grid '" + name + "' holds " +
                                              base->valueType() + " values, expected " +
                                              expected);
    const openvdb::Vec3d h = grid->voxelSize();
    detail::require_voxel_size(file.path, name, {h[0], h[1], h[2]});
    return grid;
}

openvdb::FloatGrid::Ptr require_float_grid(const VdbFile& file, const std::string& name) {
    return require_grid<openvdb::FloatGrid>(file, name, "float");
}

openvdb::Vec3SGrid::Ptr require_vec3_grid(const VdbFile& file, const std::string& name) {
    return require_grid<openvdb::Vec3SGrid>(file, name, "vec3s");
}

namespace {
// io::File::write's steps on any seekable stream (grid offsets included), so that the
// bytes go through the checked stream of an AtomicFile.
class ArchiveWriter : public openvdb::io::Archive {
  public:
    void write_to(std::ostream& os, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& metadata) const {
        Archive::write(os, grids, /*seekable=*/true, metadata);
    }
    openvdb::io::Archive::Ptr copy() const override { return std::make_shared<ArchiveWriter>(*this); }
    void write(const openvdb::GridCPtrVec&, const openvdb::MetaMap&) const override {}
};
}  // namespace

void write_vdb_atomic(const std::string& path, const openvdb::GridCPtrVec& grids,
                      const openvdb::MetaMap& metadata) {
    initialize_vdb();
    AtomicFile file(path);
    try {
        ArchiveWriter().write_to(file.stream(), grids, metadata);
    } catch (const std::exception& e) {
        throw Error(ErrorKind::OutputFile, path + ": write failed (" + e.what() + ")");
    }
    file.commit();
}

}  // namespace pyre
