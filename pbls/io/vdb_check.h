/// @file vdb_check.h
/// @brief A walk over a .vdb file's layout made before OpenVDB reads it
/// (internal to pbls::io: the level-set importer and the velocity reader).
///
/// OpenVDB 10 sizes its allocations from the lengths a file declares: a
/// damaged grid name of 1.1 GB made it allocate 8 GB, spend 46 s and print
/// the "name" in its error message (found by fuzz_vdb). This walk reads the
/// header, the file's metadata, every grid descriptor and each grid's own
/// metadata, and checks every declared string and record length and every
/// stream offset against the file's size, so such a file is refused at once
/// with the byte offset. The voxel data itself is left to OpenVDB (its
/// errors come back as exceptions, and its allocations of sizes read from
/// compressed blocks are bounded by the importer's memory check).
/// Layout (file format versions 211 to 224, as OpenVDB 10 reads them):
/// int64 magic, uint32 version, [uint32 library major, minor], [char
/// has-offsets], [char compressed, versions 220-221], uuid (36 characters,
/// or 16 bytes before 218); file metadata; int32 grid count; per grid a
/// descriptor (name, type, [instance parent] as uint32-length strings, then
/// int64 grid, block and end offsets), the grid at its grid offset
/// ([uint32 compression, 222 on], metadata), the next descriptor at the end
/// offset. Metadata is an int32 count of (name, type name, int32 size, size
/// bytes).
#pragma once

#include <string>

namespace pbls::vdb_detail {

/// Throws pbls::Error "PATH: cannot read as an OpenVDB file: byte N: ..."
/// when the layout above does not fit in the file, and for a stream written
/// without grid offsets, whose trees cannot be checked before OpenVDB reads
/// them.
void check_vdb_layout(const std::string& path);

/// An exception's text from OpenVDB shortened to `limit` characters (it may
/// quote a damaged file's bytes).
std::string short_message(const std::string& text, size_t limit = 300);

}  // namespace pbls::vdb_detail
