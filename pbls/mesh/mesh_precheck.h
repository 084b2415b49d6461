/// @file mesh_precheck.h
/// @brief Checks of OFF and PLY files made before assimp reads them
/// (internal to pbls::mesh, used by read_mesh()).
///
/// assimp 5.2.4, Debian 12's, trusts what these files declare. Fuzzing found
/// a damaged OFF file that makes its OFF reader read out of bounds and die
/// with SIGSEGV, and a PLY file with a damaged header on which its PLY reader
/// loops forever (docs/method.md sec. 4, "Reading damaged files"). Its OFF reader also
/// silently clamps an out-of-range vertex index to the last vertex and drops
/// polygons of more than 9 corners. So every OFF file is parsed here in full
/// and handed to assimp rewritten in a canonical form that holds only what
/// was checked, and a PLY file's header is checked line by line, with the
/// element counts against the bytes that follow. Errors name the file, the
/// line and the vertex or face.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace pbls::mesh_detail {

/// An OFF file rewritten for assimp.
struct CanonicalOff {
  std::string text;              ///< "[ST][N]OFF", counts, vertices, faces
  size_t polygons_fanned = 0;    ///< polygons of more than 9 corners split here
  size_t fan_triangles = 0;      ///< the triangles they became
};

/// Parses `bytes` as an ASCII OFF file (the header keyword optional, as the
/// format allows; ST, C and N prefixes; '#' comments) and returns it
/// rewritten: the vertex coordinates (and normals and texture coordinates
/// when declared) as the file's own number tokens, so assimp reads the same
/// values it would from the file; colours dropped; each face's corner list;
/// a polygon of more than 9 corners, which assimp would drop, fanned into
/// triangles from its first corner. Throws pbls::Error "PATH: cannot read
/// mesh: OFF line L: ..." for anything else, and "PATH: vertex I has a
/// non-finite coordinate (...)" for a NaN or infinity.
CanonicalOff canonical_off(std::string_view bytes, const std::string& path);

/// Checks the header of a PLY file whose first bytes are `head` (at least
/// through end_header, when the file has one) and whose size is `file_size`:
/// the magic line, exactly one format line, element and property lines of
/// the right shape with known types, every element with a property, and
/// the declared counts possible in the bytes after the header. Throws
/// pbls::Error "PATH: cannot read mesh: PLY header line L: ...".
void check_ply_header(std::string_view head, size_t file_size, const std::string& path);

}  // namespace pbls::mesh_detail
