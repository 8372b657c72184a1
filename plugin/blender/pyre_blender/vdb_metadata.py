"""File and grid metadata of an OpenVDB file, read without OpenVDB.

Blender's Python API gives a Volume's grids, their types and index-to-object matrices,
but not their metadata, where pyre keeps what the importer needs (pyre:emission_scale,
pyre:sigma_a_per_density, pyre:brightness_convention). This reads the file header, the
file's metadata and each grid's descriptor and metadata (OpenVDB's Archive layout,
file format versions 222 to 224, files written with grid offsets: OpenVDB's io::File,
Blender's and pyre's writers), and stops before the transforms and trees.
"""

import struct

VDB_MAGIC = 0x56444220
FIRST_VERSION, LAST_VERSION = 222, 224


class VdbMetadataError(Exception):
    """The file is not a VDB file this reader can parse; the message names file and cause."""


class _Cursor:
    def __init__(self, data, path, where):
        self.data, self.pos, self.path, self.where = data, 0, path, where

    def take(self, n):
        if n < 0 or self.pos + n > len(self.data):
            raise VdbMetadataError(f"{self.path}: truncated in {self.where}")
        out = self.data[self.pos:self.pos + n]
        self.pos += n
        return out

    def unpack(self, fmt):
        return struct.unpack("<" + fmt, self.take(struct.calcsize("<" + fmt)))

    def string(self):
        (n,) = self.unpack("I")
        if n > 1 << 20:
            raise VdbMetadataError(f"{self.path}: a {n}-byte string in {self.where}")
        return self.take(n).decode("utf-8", "replace")


_SCALARS = {"bool": "?", "float": "f", "double": "d", "int32": "i", "int64": "q",
            "vec3s": "3f", "vec3d": "3d", "vec3i": "3i"}


def _metadata(c):
    (count,) = c.unpack("i")
    if count < 0 or count > 1 << 16:
        raise VdbMetadataError(f"{c.path}: {count} metadata records in {c.where}")
    out = {}
    for _ in range(count):
        name, type_name = c.string(), c.string()
        (size,) = c.unpack("I")
        value = c.take(size)
        if type_name == "string":
            out[name] = value.decode("utf-8", "replace")
        elif type_name in _SCALARS and struct.calcsize("<" + _SCALARS[type_name]) == size:
            v = struct.unpack("<" + _SCALARS[type_name], value)
            out[name] = v[0] if len(v) == 1 else tuple(v)
        else:
            out[name] = value  # raw bytes of a type the importer does not use
    return out


def read_vdb_metadata(path):
    """(file metadata, {grid name: grid metadata}) of the VDB file at path."""
    try:
        with open(path, "rb") as f:
            head = f.read(1 << 16)
            c = _Cursor(head, path, "the file header")
            magic, version = c.unpack("qI")
            if magic != VDB_MAGIC:
                raise VdbMetadataError(f"{path}: not a VDB file (no OpenVDB magic number)")
            if not FIRST_VERSION <= version <= LAST_VERSION:
                raise VdbMetadataError(f"{path}: VDB file format version {version} "
                                       f"(read: {FIRST_VERSION} to {LAST_VERSION})")
            c.take(8)  # library version
            (has_offsets,) = c.unpack("B")
            c.take(36)  # UUID
            if not has_offsets:
                raise VdbMetadataError(f"{path}: written to a stream (no grid offsets)")
            c.where = "the file metadata"
            file_meta = _metadata(c)
            c.where = "the grid descriptors"
            (grid_count,) = c.unpack("i")
            pos = c.pos
            grids = {}
            for _ in range(max(grid_count, 0)):
                f.seek(pos)
                d = _Cursor(f.read(4096), path, "a grid descriptor")
                unique_name = d.string()
                d.string()  # tree type
                d.string()  # instance parent
                grid_pos, _block_pos, end_pos = d.unpack("qqq")
                if grid_pos < pos or end_pos < grid_pos:
                    raise VdbMetadataError(f"{path}: grid '{unique_name}' has offsets out of order")
                f.seek(grid_pos)
                g = _Cursor(f.read(1 << 16), path, f"grid '{unique_name}' metadata")
                g.unpack("I")  # compression flags
                name = unique_name.split("\x1e")[0]
                grids.setdefault(name, _metadata(g))
                pos = end_pos
            return file_meta, grids
    except OSError as e:
        raise VdbMetadataError(f"{path}: cannot read ({e.strerror})") from e
