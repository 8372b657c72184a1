#include "openvdb/vdb_reader.hpp"
#include "openvdb/mapped_file.hpp"

#include <openvdb/io/Archive.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/io.h>

#include <algorithm>
#include <istream>
#include <map>
#include <stdexcept>
#include <streambuf>

namespace pyre::detail {

namespace {

using openvdb::GridBase;
using openvdb::io::GridDescriptor;

// An input stream buffer over bytes in memory: seeking and telling are pointer moves.
class MemoryStreambuf : public std::streambuf {
  public:
    MemoryStreambuf(char* data, std::size_t size) { setg(data, data, data + size); }

  protected:
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
        char* base = dir == std::ios_base::beg   ? eback()
                     : dir == std::ios_base::cur ? gptr()
                                                 : egptr();
        const off_type target = (base - eback()) + off;
        if (target < 0 || target > egptr() - eback()) return pos_type(off_type(-1));
        setg(eback(), eback() + target, egptr());
        return pos_type(target);
    }
    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
        return seekoff(off_type(pos), std::ios_base::beg, which);
    }
};

// The steps of io::File::open and io::File::readGrid, on any seekable stream.
class ArchiveReader : public openvdb::io::Archive {
  public:
    VdbContents read(std::istream& is, const VdbReadPlan& plan) {
        VdbContents out;
        readHeader(is);
        stream_meta_ = std::make_shared<openvdb::io::StreamMetadata>();
        stream_meta_->setSeekable(true);
        openvdb::io::setStreamMetadataPtr(is, stream_meta_, /*transfer=*/false);
        setFormatVersion(is);
        setLibraryVersion(is);
        setDataCompression(is);
        out.metadata = std::make_shared<openvdb::MetaMap>();
        out.metadata->readMeta(is);
        if (!inputHasGridOffsets()) return read_sequential(is, plan, out);

        std::vector<GridDescriptor> descriptors;
        for (int i = 0, n = readGridCount(is); i < n; ++i) {
            GridDescriptor gd;
            gd.read(is);
            descriptors.push_back(gd);
            gd.seekToEnd(is);
        }
        // io::File keeps descriptors in a multimap by name: the same order here.
        std::stable_sort(descriptors.begin(), descriptors.end(),
                         [](const GridDescriptor& a, const GridDescriptor& b) {
                             return a.gridName() < b.gridName();
                         });
        std::vector<std::string> names;
        for (const auto& gd : descriptors) {
            names.push_back(gd.gridName());
            out.listing.emplace_back(gd.gridName(), value_type(gd));
        }
        const std::vector<std::string> wanted = plan.select ? plan.select(names) : names;
        // The first descriptor of each wanted name (as io::File::readGrid(name) picks).
        std::vector<const GridDescriptor*> chosen;
        for (const auto& gd : descriptors) {
            const bool want = !plan.select || std::find(wanted.begin(), wanted.end(),
                                                        gd.gridName()) != wanted.end();
            const bool seen = std::any_of(
                chosen.begin(), chosen.end(),
                [&](const GridDescriptor* c) { return c->gridName() == gd.gridName(); });
            if (want && (!plan.select || !seen)) chosen.push_back(&gd);
        }
        if (plan.before_trees) {
            std::size_t bytes = 0;
            for (const GridDescriptor* gd : chosen) bytes += recorded_memory_bytes(*gd, is);
            plan.before_trees(bytes);
        }
        std::map<std::string, GridBase::Ptr> by_unique_name;  // parents of instances, read once
        const auto read_one = [&](const GridDescriptor& gd) {
            auto it = by_unique_name.find(gd.uniqueName());
            if (it != by_unique_name.end()) return it->second;
            GridBase::Ptr grid = create_grid(gd);
            gd.seekToGrid(is);
            Archive::readGrid(grid, gd, is);
            by_unique_name[gd.uniqueName()] = grid;
            return grid;
        };
        for (const GridDescriptor* gd : chosen) {
            GridBase::Ptr grid = read_one(*gd);
            if (gd->isInstance()) {
                const std::string parent_name =
                    GridDescriptor::nameAsString(gd->instanceParentName());
                const auto parent = std::find_if(
                    descriptors.begin(), descriptors.end(), [&](const GridDescriptor& d) {
                        return d.uniqueName() == gd->instanceParentName() ||
                               d.gridName() == parent_name;
                    });
                if (parent == descriptors.end())
                    throw std::runtime_error("missing instance parent '" + parent_name +
                                             "' of grid '" + gd->gridName() + "'");
                grid->setTree(read_one(*parent)->baseTreePtr());
            }
            out.grids.push_back(grid);
        }
        return out;
    }

  private:
    static GridBase::Ptr create_grid(const GridDescriptor& gd) {
        if (!GridBase::isRegistered(gd.gridType()))
            throw std::runtime_error("grid '" + gd.gridName() + "' has unknown type " +
                                     gd.gridType());
        GridBase::Ptr grid = GridBase::createGrid(gd.gridType());
        grid->setSaveFloatAsHalf(gd.saveFloatAsHalf());
        return grid;
    }
    static std::string value_type(const GridDescriptor& gd) {
        return GridBase::isRegistered(gd.gridType())
                   ? GridBase::createGrid(gd.gridType())->valueType()
                   : gd.gridType();
    }
    // The in-memory size OpenVDB recorded when writing the grid (0 when absent).
    static std::size_t recorded_memory_bytes(const GridDescriptor& gd, std::istream& is) {
        GridBase::Ptr grid = create_grid(gd);
        gd.seekToGrid(is);
        readGridCompression(is);
        grid->readMeta(is);
        const auto bytes = grid->getMetadata<openvdb::Int64Metadata>(GridBase::META_FILE_MEM_BYTES);
        return bytes && bytes->value() > 0 ? static_cast<std::size_t>(bytes->value()) : 0;
    }
    // Files without grid offsets: every grid in turn, as io::File::open does.
    VdbContents& read_sequential(std::istream& is, const VdbReadPlan& plan, VdbContents& out) {
        if (plan.before_trees) plan.before_trees(0);
        std::vector<GridDescriptor> descriptors;
        openvdb::GridPtrVec grids;
        NamedGridMap named;
        for (int i = 0, n = readGridCount(is); i < n; ++i) {
            GridDescriptor gd;
            gd.read(is);
            GridBase::Ptr grid = create_grid(gd);
            Archive::readGrid(grid, gd, is);
            descriptors.push_back(gd);
            grids.push_back(grid);
            named[gd.uniqueName()] = grid;
        }
        for (const auto& gd : descriptors) connectInstance(gd, named);
        // io::File keeps such files' grids in file order.
        std::vector<std::string> names;
        for (std::size_t i = 0; i < grids.size(); ++i) {
            names.push_back(descriptors[i].gridName());
            out.listing.emplace_back(descriptors[i].gridName(), grids[i]->valueType());
        }
        const std::vector<std::string> wanted = plan.select ? plan.select(names) : names;
        for (std::size_t i = 0; i < grids.size(); ++i) {
            const bool want = std::find(wanted.begin(), wanted.end(), names[i]) != wanted.end();
            const bool seen = std::find(names.begin(), names.begin() + long(i), names[i]) !=
                              names.begin() + long(i);
            if (!plan.select || (want && !seen)) out.grids.push_back(grids[i]);
        }
        return out;
    }

    openvdb::io::StreamMetadata::Ptr stream_meta_;
};

}  // namespace

VdbContents read_vdb_mapped(const std::string& path, const VdbReadPlan& plan) {
    const MappedBytes bytes(path);
    MemoryStreambuf buffer(bytes.data(), bytes.size());
    std::istream is(&buffer);
    is.exceptions(std::ios_base::badbit);
    ArchiveReader reader;
    return reader.read(is, plan);
}

}  // namespace pyre::detail
