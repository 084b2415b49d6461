#include "render/tracing/mesh.h"

#include "pbls/base/error.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <filesystem>

namespace pbls::render {

void TriangleMesh::transform(const Transform& xf) {
  if (xf.is_identity()) return;
  const Mat3f nm = xf.linear.inverse().transpose();
  for (auto& p : positions) p = xf.point(p);
  for (auto& n : normals) n = (nm * n).normalized();
  // A mirroring transform turns counter-clockwise triangles clockwise.
  if (xf.linear.determinant() < 0.0f)
    for (size_t t = 0; t + 2 < indices.size(); t += 3) std::swap(indices[t + 1], indices[t + 2]);
}

TriangleMesh load_mesh(const std::string& path, bool smooth) {
  if (!std::filesystem::is_regular_file(path)) throw Error("mesh " + path + ": no such file");
  Assimp::Importer importer;
  // Lines and points are dropped: they have no area to render.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_LINE | aiPrimitiveType_POINT);
  unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                   aiProcess_PreTransformVertices;
  if (smooth) flags |= aiProcess_GenSmoothNormals;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene || !scene->mRootNode) throw Error("mesh " + path + ": " + importer.GetErrorString());
  TriangleMesh mesh;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const uint32_t base = uint32_t(mesh.positions.size());
    const bool has_n = am->HasNormals() && smooth;
    const bool has_uv = am->HasTextureCoords(0);
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw Error("mesh " + path + ": vertex " + std::to_string(v) + " of mesh " + std::to_string(m) +
                    " is not finite");
      mesh.positions.emplace_back(p.x, p.y, p.z);
      if (has_n) {
        Vec3f n(am->mNormals[v].x, am->mNormals[v].y, am->mNormals[v].z);
        const float len = n.norm();
        mesh.normals.push_back(len > 0.0f && std::isfinite(len) ? Vec3f(n / len) : Vec3f(0, 0, 1));
      }
      if (has_uv) mesh.uvs.emplace_back(am->mTextureCoords[0][v].x, am->mTextureCoords[0][v].y);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) mesh.indices.push_back(base + face.mIndices[k]);
    }
  }
  // Keep the optional arrays all-or-nothing across sub-meshes.
  if (mesh.normals.size() != mesh.positions.size()) mesh.normals.clear();
  if (mesh.uvs.size() != mesh.positions.size()) mesh.uvs.clear();
  if (mesh.indices.empty()) throw Error("mesh " + path + ": the file holds no triangles");
  return mesh;
}

TriangleMesh make_torus_mesh(const Vec3f& center, float major, float minor, int n_major, int n_minor) {
  if (n_major < 3 || n_minor < 3 || !(major > minor) || !(minor > 0.0f))
    throw Error("torus mesh: need major > minor > 0 and at least 3 segments each way");
  TriangleMesh mesh;
  mesh.positions.reserve(size_t(n_major) * size_t(n_minor));
  for (int i = 0; i < n_major; ++i) {
    const double u = 2.0 * M_PI * double(i) / double(n_major);
    for (int j = 0; j < n_minor; ++j) {
      const double v = 2.0 * M_PI * double(j) / double(n_minor);
      const double q = double(major) + double(minor) * std::cos(v);
      const Vec3f n(float(std::cos(u) * std::cos(v)), float(std::sin(u) * std::cos(v)), float(std::sin(v)));
      mesh.positions.push_back(center + Vec3f(float(q * std::cos(u)), float(q * std::sin(u)),
                                              float(double(minor) * std::sin(v))));
      mesh.normals.push_back(n);
      mesh.uvs.emplace_back(float(i) / float(n_major), float(j) / float(n_minor));
    }
  }
  auto id = [&](int i, int j) { return uint32_t((i % n_major) * n_minor + (j % n_minor)); };
  mesh.indices.reserve(size_t(n_major) * size_t(n_minor) * 6);
  for (int i = 0; i < n_major; ++i) {
    for (int j = 0; j < n_minor; ++j) {
      // (u, v) increase counter-clockwise seen from outside.
      const uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      mesh.indices.insert(mesh.indices.end(), {a, b, c, a, c, d});
    }
  }
  return mesh;
}

}  // namespace pbls::render
