#include "pbls/io/vdb.h"

#include "pbls/base/atomic_file.h"
#include "pbls/base/error.h"
#include "pbls/base/format.h"
#include "pbls/base/memory.h"

#include "vdb_check.h"

#include <Eigen/Geometry>
#include <assimp/Exporter.hpp>
#include <assimp/scene.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <mutex>
#include <sstream>

namespace pbls {

namespace {

std::string describe(const openvdb::GridBase& g) {
  return "'" + g.getName() + "' (" + g.valueType() + ", class " +
         openvdb::GridBase::gridClassToString(g.getGridClass()) + ")";
}

// Samples Dolbow phi at the voxel centres that can lie within the band:
// those inside acceleration-grid cells holding a point with |value| below
// the band plus the cell's diagonal (a voxel farther than that from every
// such point cannot be within the band, since values are distances).
openvdb::FloatGrid::Ptr sample_grid(const LevelSet<3>& ls, const VdbExportParams& p) {
  if (!(p.voxel_size > 0.0) || !std::isfinite(p.voxel_size))
    throw Error("OpenVDB export: voxel size must be positive, got " + std::to_string(p.voxel_size));
  if (p.half_width < 1 || p.half_width > 64)
    throw Error("OpenVDB export: half-width must be 1..64 voxels, got " + std::to_string(p.half_width));
  // The band test below reads the points' values, which a level set
  // released for rendering (LevelSet::release_refit_data) no longer has.
  if (!ls.refittable())
    throw Error("OpenVDB export: the level set's values were released for rendering; export the level set as built");
  init_openvdb();
  const double h = p.voxel_size;
  const float band = float(p.half_width * h);
  const auto& g = ls.grid();
  const auto& pts = ls.points();
  const float cell = g.cell_size();
  const float reach = band + std::sqrt(3.0f) * cell;
  auto near_band = [&](size_t l) {
    for (uint32_t i = g.cell_begin(l), e = g.cell_end(l); i < e; ++i)
      if (std::abs(pts.value[i]) < reach) return true;
    return false;
  };
  struct Voxel {
    openvdb::Coord ijk;
    float value;
  };
  // Refused before any voxel is made when it cannot fit: at most
  // (cell / h + 1)^3 voxels in each cell near the band, each a Voxel in a
  // thread's list and in the sorted copy (2 x 16 bytes) and a leaf value in
  // the tree (4 bytes, plus its active mask and node overhead: 8).
  {
    size_t near = 0;
    for (size_t l = 0; l < g.num_cells(); ++l) near += near_band(l);
    const double per_cell = std::pow(double(cell) / h + 1.0, 3.0);
    const double voxels = double(near) * per_cell;
    const double bytes = voxels * 40.0;
    check_memory("OpenVDB export: a voxel size of " + format_number(h) + " (" + format_number(voxels) +
                     " voxels at most, in " + std::to_string(near) + " cells of the band)",
                 bytes >= 1.8e19 ? UINT64_MAX : uint64_t(bytes), "40 bytes a voxel while the grid is built");
  }
  // OpenVDB's linear map needs a determinant h^3 above its tolerance
  // (1e-15 for doubles): it throws ArithmeticError ("Non-zero scale values
  // required") for voxels below about 1e-5.
  auto grid = openvdb::FloatGrid::create(band);
  try {
    grid->setTransform(openvdb::math::Transform::createLinearTransform(h));
  } catch (const openvdb::Exception& e) {
    throw Error("OpenVDB export: a voxel size of " + format_number(h) + " is too small for OpenVDB's transform (" +
                e.what() + "); give a voxel size of 1e-5 or more, or scale the scene");
  }
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  grid->setName(p.grid_name);

  tbb::enumerable_thread_specific<std::vector<Voxel>> found;
  tbb::parallel_for(size_t(0), g.num_cells(), [&](size_t l) {
    if (!near_band(l)) return;
    const Box<3> box = g.cell_box(g.unlinear(l));
    // Voxel ijk sits at world h * ijk; it belongs to the cell holding that
    // point, so each voxel is visited once.
    openvdb::Coord lo, hi;
    for (int k = 0; k < 3; ++k) {
      lo[k] = int(std::ceil(double(box.lo[k]) / h));
      hi[k] = int(std::ceil(double(box.hi[k]) / h)) - 1;
    }
    auto& out = found.local();
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const Vec3f w(float(x * h), float(y * h), float(z * h));
          const auto s = ls.dolbow<kValue>(w);
          if (s.valid() && std::abs(s.value) < band) out.push_back({openvdb::Coord(x, y, z), s.value});
        }
  });
  // Insert in coordinate order so the tree (and the file) is the same for
  // any thread count.
  std::vector<Voxel> all;
  for (auto& v : found) all.insert(all.end(), v.begin(), v.end());
  std::sort(all.begin(), all.end(), [](const Voxel& a, const Voxel& b) { return a.ijk < b.ijk; });
  auto acc = grid->getAccessor();
  for (const Voxel& v : all) acc.setValue(v.ijk, v.value);
  openvdb::tools::signedFloodFill(grid->tree());
  openvdb::tools::pruneLevelSet(grid->tree());
  return grid;
}

}  // namespace

void init_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

PointCloud<3> read_vdb_level_set(const std::string& path, const std::string& grid_name, VdbGridInfo* info) {
  init_openvdb();
  if (!std::filesystem::exists(path)) throw Error(path + ": no such file");
  vdb_detail::check_vdb_layout(path);
  openvdb::GridPtrVecPtr grids;
  try {
    openvdb::io::File file(path);
    // Not delay-loaded: every voxel is read below anyway, and a delayed load
    // maps the file and first copies it to a private temporary (OpenVDB
    // does so for files under OPENVDB_DELAYED_LOAD_COPY_MAX_BYTES, to
    // survive the file changing), an extra copy of each file read.
    file.open(/*delayLoad=*/false);
    // Refused before the trees are read when they and the points made from
    // them cannot fit: OpenVDB's writer stores each grid's in-memory size
    // and active voxel count in its metadata (file_mem_bytes,
    // file_voxel_count; 0 when a writer left them out). Each active voxel
    // becomes a point of the level set: 128 bytes, as a mesh conversion's
    // points (scene_shapes.cpp), for the point, its fit and the grid.
    uint64_t tree_bytes = 0, voxels = 0;
    const openvdb::GridPtrVecPtr metas = file.readAllGridMetadata();  // held: the loop reads through it
    for (const auto& meta : *metas) {
      auto count = [&](const char* key) -> uint64_t {
        const auto m = meta->getMetadata<openvdb::Int64Metadata>(key);
        return m && m->value() > 0 ? uint64_t(m->value()) : 0;
      };
      tree_bytes += count(openvdb::GridBase::META_FILE_MEM_BYTES);
      if (grid_name.empty() || meta->getName() == grid_name)
        voxels = std::max(voxels, count(openvdb::GridBase::META_FILE_VOXEL_COUNT));
    }
    const uint64_t cap = UINT64_MAX / 256;
    check_memory(path + ": a grid of " + std::to_string(voxels) + " active voxels",
                 std::min(tree_bytes, cap) + std::min(voxels, cap) * 128,
                 bytes_text(tree_bytes) + " of trees as the file says, and 128 bytes a point made from a voxel");
    grids = file.getGrids();
    file.close();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path + ": cannot read as an OpenVDB file: " + vdb_detail::short_message(e.what()));
  }
  openvdb::FloatGrid::Ptr grid;
  std::string present;
  for (const auto& gb : *grids) {
    present += (present.empty() ? "" : ", ") + describe(*gb);
    if (!grid_name.empty() && gb->getName() != grid_name) continue;
    if (grid) continue;
    auto fg = openvdb::gridPtrCast<openvdb::FloatGrid>(gb);
    if (!grid_name.empty()) {
      if (!fg) throw Error(path + ": grid " + describe(*gb) + " is not a float grid");
      if (gb->getGridClass() != openvdb::GRID_LEVEL_SET)
        throw Error(path + ": grid " + describe(*gb) + " is not a level set");
      grid = fg;
    } else if (fg && gb->getGridClass() == openvdb::GRID_LEVEL_SET) {
      grid = fg;
    }
  }
  if (!grid) {
    if (!grid_name.empty())
      throw Error(path + ": no grid named '" + grid_name + "'; grids: " + (present.empty() ? "none" : present));
    throw Error(path + ": no float level-set grid; grids: " + (present.empty() ? "none" : present));
  }
  const openvdb::Vec3d vs = grid->voxelSize();
  if (!grid->transform().isLinear() || std::abs(vs[0] - vs[1]) > 1e-9 * vs[0] || std::abs(vs[0] - vs[2]) > 1e-9 * vs[0])
    throw Error(path + ": grid '" + grid->getName() + "' has a non-uniform or non-linear transform (voxel size " +
                std::to_string(vs[0]) + ", " + std::to_string(vs[1]) + ", " + std::to_string(vs[2]) +
                "); distances would not be Euclidean");
  PointCloud<3> cloud;
  cloud.reserve(grid->activeVoxelCount());
  size_t tiles = 0;
  for (auto it = grid->cbeginValueOn(); it; ++it) {
    if (!it.isVoxelValue()) {
      ++tiles;
      continue;
    }
    const openvdb::Vec3d w = grid->indexToWorld(it.getCoord());
    cloud.push_back(Vec3f(float(w[0]), float(w[1]), float(w[2])), *it);
  }
  cloud.validate(path);
  if (info) {
    info->name = grid->getName();
    info->voxel_size = vs[0];
    info->active_voxels = cloud.size();
    info->active_tiles = tiles;
    info->background = grid->background();
  }
  return cloud;
}

size_t write_vdb_level_set(const std::string& path, const LevelSet<3>& ls, const VdbExportParams& params) {
  auto grid = sample_grid(ls, params);
  const size_t n = grid->activeVoxelCount();
  write_atomically(path, [&](const std::string& tmp) {
    try {
      openvdb::io::File file(tmp);
      file.write({grid});
      file.close();
    } catch (const std::exception& e) {
      throw Error(path + ": cannot write OpenVDB file: " + e.what());
    }
  });
  return n;
}

double PolygonMesh::signed_volume() const {
  // Divergence theorem over a fan triangulation of each face.
  double v = 0.0;
  for (const auto& f : faces)
    for (size_t k = 1; k + 1 < f.size(); ++k) {
      const Vec3d a = vertices[f[0]].cast<double>(), b = vertices[f[k]].cast<double>(),
                  c = vertices[f[k + 1]].cast<double>();
      v += a.dot(b.cross(c)) / 6.0;
    }
  return v;
}

PolygonMesh zero_set_mesh(const LevelSet<3>& ls, const VdbExportParams& params, double adaptivity) {
  if (!(adaptivity >= 0.0 && adaptivity <= 1.0))
    throw Error("mesh export: adaptivity must be in [0, 1], got " + std::to_string(adaptivity));
  auto grid = sample_grid(ls, params);
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, tris, quads, 0.0, adaptivity);
  PolygonMesh m;
  m.vertices.reserve(points.size());
  for (const auto& p : points) m.vertices.emplace_back(p[0], p[1], p[2]);
  for (const auto& t : tris) m.faces.push_back({t[0], t[1], t[2]});
  for (const auto& q : quads) m.faces.push_back({q[0], q[1], q[2], q[3]});
  // volumeToMesh's winding is not documented as outward; make it so.
  if (m.signed_volume() < 0.0)
    for (auto& f : m.faces) std::reverse(f.begin(), f.end());
  return m;
}

void write_mesh(const std::string& path, const PolygonMesh& mesh) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  // OBJ without a material library: the exporter would name the .mtl after
  // the temporary file, leaving it behind and referencing it from the .obj.
  const char* format = ext == ".obj" ? "objnomtl" : ext == ".ply" ? "plyb" : ext == ".stl" ? "stlb" : nullptr;
  if (!format) throw Error(path + ": unknown mesh format '" + ext + "'; use .obj, .ply or .stl");
  const bool triangles_only = ext == ".stl";

  aiScene scene;
  scene.mRootNode = new aiNode();
  scene.mRootNode->mNumMeshes = 1;
  scene.mRootNode->mMeshes = new unsigned[1]{0};
  scene.mNumMaterials = 1;
  scene.mMaterials = new aiMaterial*[1]{new aiMaterial()};
  scene.mNumMeshes = 1;
  scene.mMeshes = new aiMesh*[1]{new aiMesh()};
  aiMesh* am = scene.mMeshes[0];
  am->mMaterialIndex = 0;
  am->mNumVertices = unsigned(mesh.vertices.size());
  am->mVertices = new aiVector3D[mesh.vertices.size()];
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    am->mVertices[i] = aiVector3D(mesh.vertices[i].x(), mesh.vertices[i].y(), mesh.vertices[i].z());
  std::vector<std::vector<uint32_t>> faces;
  for (const auto& f : mesh.faces) {
    if (f.size() < 3) throw Error(path + ": a face with fewer than 3 vertices");
    for (uint32_t v : f)
      if (v >= mesh.vertices.size()) throw Error(path + ": face refers to vertex " + std::to_string(v) + " of " +
                                                 std::to_string(mesh.vertices.size()));
    if (triangles_only && f.size() > 3)
      for (size_t k = 1; k + 1 < f.size(); ++k) faces.push_back({f[0], f[k], f[k + 1]});
    else
      faces.push_back(f);
  }
  am->mNumFaces = unsigned(faces.size());
  am->mFaces = new aiFace[faces.size()];
  unsigned types = 0;
  for (size_t i = 0; i < faces.size(); ++i) {
    aiFace& af = am->mFaces[i];
    af.mNumIndices = unsigned(faces[i].size());
    af.mIndices = new unsigned[faces[i].size()];
    std::copy(faces[i].begin(), faces[i].end(), af.mIndices);
    types |= faces[i].size() == 3 ? aiPrimitiveType_TRIANGLE : aiPrimitiveType_POLYGON;
  }
  am->mPrimitiveTypes = types;

  write_atomically(path, [&](const std::string& tmp) {
    Assimp::Exporter exporter;
    if (exporter.Export(&scene, format, tmp) != AI_SUCCESS)
      throw Error(path + ": mesh export failed: " + exporter.GetErrorString());
  });
}

}  // namespace pbls
