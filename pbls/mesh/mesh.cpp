#include "pbls/mesh/mesh.h"

#include "pbls/base/atomic_file.h"
#include "pbls/base/error.h"
#include "pbls/mesh/repair.h"

#include "mesh_precheck.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_map>

namespace pbls {

double TriangleMesh::total_area() const {
  double a = 0.0;
  for (size_t f = 0; f < faces.size(); ++f) a += area(f);
  return a;
}

BoxD TriangleMesh::bounds() const {
  BoxD b;
  for (const Face& f : faces)
    for (uint32_t v : f) b.extend(vertices[v]);
  return b;
}

std::vector<std::string> MeshReport::notes() const {
  std::vector<std::string> n;
  auto add = [&](size_t count, const std::string& text) {
    if (count) n.push_back(std::to_string(count) + " " + text);
  };
  add(polygons_split, "polygons split into triangles");
  add(non_triangles_dropped, "point or line primitives ignored");
  add(vertices_merged, "duplicate vertices merged");
  add(unreferenced_vertices, "unreferenced vertices removed");
  add(degenerate_faces, "degenerate (zero-area) faces dropped");
  add(duplicate_faces, "duplicate faces dropped");
  add(faces_reoriented, "faces re-oriented to agree with their neighbours");
  add(patches_inverted, "inside-out patches flipped to face outward");
  add(cavities, "patches inside another oriented inward as cavities");
  add(non_orientable_patches, "non-orientable patches (left as they are)");
  add(boundary_edges, "boundary edges: the mesh is open; inside is decided by winding numbers");
  add(non_manifold_edges, "non-manifold edges (three or more faces)");
  return n;
}

namespace {

std::string coordinate_text(const aiVector3D& v) {
  std::ostringstream os;
  os << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return os.str();
}

// Exact position equality: the weld joins only what assimp's readers split
// (one mesh per OBJ group or material), never vertices that merely lie close.
struct PositionHash {
  size_t operator()(const Vec3d& p) const {
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (int k = 0; k < 3; ++k) {
      const double c = p[k] == 0.0 ? 0.0 : p[k];  // +0 and -0 are one position
      uint64_t bits;
      std::memcpy(&bits, &c, sizeof bits);
      h ^= bits + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    }
    return size_t(h);
  }
};
struct PositionEqual {
  bool operator()(const Vec3d& a, const Vec3d& b) const { return a == b; }
};

}  // namespace

namespace {

/// A mesh file's bytes held in memory (load_mesh_from_memory).
struct MemoryFile {
  const void* data;
  size_t size;
};

/// A PLY header longer than this is refused (headers are a few hundred bytes;
/// the limit only bounds what is read to look for end_header).
constexpr size_t kPlyHeaderBytes = size_t(1) << 20;

/// The first `limit` bytes of a file (fewer when it is shorter) and its size.
std::string read_file_head(const std::string& path, size_t limit, size_t* size) {
  std::ifstream in(path, std::ios::binary);
  // The message assimp gives for a file it cannot open, which tests match.
  if (!in) throw Error(path + ": cannot read mesh: Unable to open file \"" + path + "\".");
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  if (end < 0) throw Error(path + ": cannot read mesh: not a seekable file");
  *size = size_t(end);
  in.seekg(0);
  std::string head(std::min(limit, *size), '\0');
  in.read(head.data(), std::streamsize(head.size()));
  if (!in) throw Error(path + ": cannot read mesh: a read error");
  return head;
}

std::string read_file_bytes(const std::string& path) {
  size_t size;
  return read_file_head(path, SIZE_MAX, &size);
}

/// read_mesh() of the file at `path`, or of `memory` read as that file.
TriangleMesh read_mesh(const std::string& path, const MemoryFile* memory, MeshReport* report_out,
                       MeshShading* shading) {
  MeshReport report;
  report.source = path;
  Assimp::Importer importer;
  // First read without post-processing: the OFF and PLY readers then keep the
  // file's vertex list, so a bad coordinate can be named by its index before
  // triangulation and joining reorder everything (and before the join, which
  // compares positions, is fed a NaN). From memory assimp picks the reader
  // by the extension it is given as a hint, as ReadFile does by the name's.
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = char(std::tolower(static_cast<unsigned char>(c)));
  // OFF and PLY files are checked by us before assimp sees them
  // (mesh_precheck.h): an OFF file goes to assimp rewritten from what was
  // checked, a PLY file after its header was.
  mesh_detail::CanonicalOff off;
  MemoryFile checked_off{nullptr, 0};
  if (extension == ".off") {
    off = mesh_detail::canonical_off(
        memory ? std::string_view(static_cast<const char*>(memory->data), memory->size) : std::string_view(read_file_bytes(path)),
        path);
    checked_off = {off.text.data(), off.text.size()};
    memory = &checked_off;
  } else if (extension == ".ply") {
    if (memory) {
      mesh_detail::check_ply_header(std::string_view(static_cast<const char*>(memory->data), memory->size),
                                    memory->size, path);
    } else {
      size_t size = 0;
      const std::string head = read_file_head(path, kPlyHeaderBytes, &size);
      mesh_detail::check_ply_header(head, size, path);
    }
  }
  const aiScene* scene =
      memory ? importer.ReadFileFromMemory(memory->data, memory->size, 0,
                                           extension.empty() ? "" : extension.c_str() + 1)
             : importer.ReadFile(path, 0);
  if (!scene) throw Error(path + ": cannot read mesh: " + importer.GetErrorString());
  // The polygons fanned before assimp count as the file's polygons.
  report.polygons_split += off.polygons_fanned;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    std::vector<char> used(mesh->mNumVertices, 0);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      ++report.input_faces;
      if (face.mNumIndices > 3) ++report.polygons_split;
      if (face.mNumIndices < 3) ++report.non_triangles_dropped;
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] < mesh->mNumVertices) used[face.mIndices[k]] = 1;
    }
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D& v = mesh->mVertices[i];
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
        std::ostringstream os;
        os << path << ": ";
        if (scene->mNumMeshes > 1) os << "mesh " << m << ", ";
        os << "vertex " << i << " has a non-finite coordinate " << coordinate_text(v);
        throw Error(os.str());
      }
      ++report.input_vertices;
      if (!used[i]) ++report.unreferenced_vertices;
    }
  }

  // A fanned polygon is one face of the file, not its triangles.
  report.input_faces -= off.fan_triangles - off.polygons_fanned;

  unsigned steps = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices |
                   aiProcess_ValidateDataStructure;
  if (shading) {
    // assimp runs its steps in a fixed order, whatever the order of the
    // flags: normals are generated (only for meshes without) before the
    // join, which then keeps corners apart that differ in normal or uv.
    importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_LINE | aiPrimitiveType_POINT);
    steps |= aiProcess_SortByPType | aiProcess_GenSmoothNormals;
  } else {
    importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                                            aiComponent_COLORS | aiComponent_TEXCOORDS |
                                                            aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS);
    steps |= aiProcess_RemoveComponent;
  }
  scene = importer.ApplyPostProcessing(steps);
  if (!scene) throw Error(path + ": cannot read mesh: " + importer.GetErrorString());

  TriangleMesh out;
  MeshShading attributes;
  bool all_normals = true, all_uvs = true;
  std::unordered_map<Vec3d, uint32_t, PositionHash, PositionEqual> index_of;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    std::vector<uint32_t> remap(mesh->mNumVertices);
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D& v = mesh->mVertices[i];
      const Vec3d p(double(v.x), double(v.y), double(v.z));
      if (!p.allFinite()) {  // a node transform overflowed
        std::ostringstream os;
        os << path << ": vertex " << i << " of mesh " << m << " is non-finite after applying the node transforms";
        throw Error(os.str());
      }
      auto [it, inserted] = index_of.try_emplace(p, uint32_t(out.vertices.size()));
      if (inserted) out.vertices.push_back(p);
      remap[i] = it->second;
    }
    const bool has_normals = mesh->HasNormals(), has_uvs = mesh->HasTextureCoords(0);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      out.faces.push_back({remap[face.mIndices[0]], remap[face.mIndices[1]], remap[face.mIndices[2]]});
      if (!shading) continue;
      all_normals = all_normals && has_normals;
      all_uvs = all_uvs && has_uvs;
      for (unsigned k = 0; k < 3; ++k) {
        const unsigned i = face.mIndices[k];
        if (all_normals) {
          // A zero or broken normal (a degenerate face's) still shades.
          const Vec3f n(mesh->mNormals[i].x, mesh->mNormals[i].y, mesh->mNormals[i].z);
          const float len = n.norm();
          attributes.normals.push_back(len > 0.0f && std::isfinite(len) ? Vec3f(n / len) : Vec3f(0, 0, 1));
        }
        if (all_uvs) attributes.uvs.emplace_back(mesh->mTextureCoords[0][i].x, mesh->mTextureCoords[0][i].y);
      }
    }
  }
  const size_t referenced = report.input_vertices - report.unreferenced_vertices;
  report.vertices_merged = referenced > out.vertices.size() ? referenced - out.vertices.size() : 0;
  if (out.faces.empty()) throw Error(path + ": the file holds no triangles");
  report.triangles = out.faces.size();
  if (shading) {
    if (!all_normals) attributes.normals.clear();
    if (!all_uvs) attributes.uvs.clear();
    *shading = std::move(attributes);
  }
  if (report_out) *report_out = report;
  return out;
}

}  // namespace

TriangleMesh read_mesh(const std::string& path, MeshReport* report_out, MeshShading* shading) {
  return read_mesh(path, nullptr, report_out, shading);
}

TriangleMesh load_mesh(const std::string& path, MeshReport* report_out) {
  MeshReport report;
  TriangleMesh mesh = read_mesh(path, nullptr, &report, nullptr);
  repair_mesh(mesh, report);
  if (report_out) *report_out = report;
  return mesh;
}

TriangleMesh load_mesh_from_memory(const void* data, size_t size, const std::string& name, MeshReport* report_out) {
  MeshReport report;
  const MemoryFile memory{data, size};
  TriangleMesh mesh = read_mesh(name, &memory, &report, nullptr);
  repair_mesh(mesh, report);
  if (report_out) *report_out = report;
  return mesh;
}

void write_off(const std::string& path, const TriangleMesh& mesh) {
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp);
    if (!f) throw Error(path + ": cannot open for writing");
    f.precision(17);
    f << "OFF\n" << mesh.vertices.size() << " " << mesh.faces.size() << " 0\n";
    for (const Vec3d& v : mesh.vertices) f << v.x() << " " << v.y() << " " << v.z() << "\n";
    for (const Face& t : mesh.faces) f << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
    if (!f.flush()) throw Error(path + ": write failed");
  });
}

}  // namespace pbls
