#include "pbls/io/velocity.h"

#include "pbls/base/error.h"

#include "vdb_check.h"
#include "pbls/io/ply.h"
#include "pbls/io/vdb.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <sstream>

namespace pbls {

namespace {

std::string class_name(const openvdb::GridBase& g) {
  return openvdb::GridBase::gridClassToString(g.getGridClass());
}

// Reads the vector grid of one file and checks every value.
openvdb::Vec3SGrid::Ptr read_frame(const std::string& path, const std::string& name) {
  if (!std::filesystem::exists(path)) throw Error(path + ": no such file");
  init_openvdb();
  vdb_detail::check_vdb_layout(path);
  openvdb::GridPtrVecPtr grids;
  try {
    openvdb::io::File file(path);
    file.open();
    grids = file.getGrids();
    file.close();
  } catch (const std::exception& e) {
    throw Error(path + ": cannot read as an OpenVDB file: " + vdb_detail::short_message(e.what()));
  }
  std::string present;
  openvdb::GridBase::Ptr chosen;
  for (const auto& g : *grids) {
    present += (present.empty() ? "" : ", ") + ("'" + g->getName() + "' (" + g->valueType() + ")");
    if (!chosen && (name.empty() ? g->isType<openvdb::Vec3SGrid>() : g->getName() == name)) chosen = g;
  }
  if (!chosen)
    throw Error(path + ": " + (name.empty() ? std::string("no float vector grid") : "no grid '" + name + "'") +
                "; grids: " + (present.empty() ? "none" : present));
  auto vec = openvdb::gridPtrCast<openvdb::Vec3SGrid>(chosen);
  if (!vec)
    throw Error(path + ": grid '" + chosen->getName() + "' holds " + chosen->valueType() + " (class " +
                class_name(*chosen) + "), not a float vector (vec3s) velocity grid");
  auto bad = [&](const openvdb::Vec3f& v) { return !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]); };
  if (bad(vec->background())) throw Error(path + ": grid '" + vec->getName() + "': non-finite background value");
  for (auto it = vec->cbeginValueOn(); it; ++it) {
    if (!bad(*it)) continue;
    const openvdb::Coord c = it.getCoord();
    const openvdb::Vec3d w = vec->indexToWorld(c);
    std::ostringstream os;
    os << path << ": grid '" << vec->getName() << "': non-finite velocity at voxel (" << c[0] << ", " << c[1] << ", "
       << c[2] << "), world (" << w[0] << ", " << w[1] << ", " << w[2] << ")";
    throw Error(os.str());
  }
  return vec;
}

class VdbVelocityField : public VelocityField<3> {
 public:
  VdbVelocityField(std::string source, std::vector<openvdb::Vec3SGrid::Ptr> frames, double fps, std::string pattern,
                   int first_frame)
      : source_(std::move(source)),
        frames_(std::move(frames)),
        fps_(fps),
        pattern_(std::move(pattern)),
        first_(first_frame) {
    staggered_ = frames_.front()->getGridClass() == openvdb::GRID_STAGGERED;
    // One voxel along world axes for the Jacobian's central difference.
    step_ = frames_.front()->transform().voxelSize()[0];
  }

  Vec3d velocity(const Vec3d& x, double t) const override {
    double w1 = 0.0;
    const size_t f0 = frame_at(t, &w1);
    Vec3d u = sample(*frames_[f0], x);
    if (w1 > 0.0) u = (1.0 - w1) * u + w1 * sample(*frames_[f0 + 1], x);
    return u;
  }
  MatD<3> jacobian(const Vec3d& x, double t) const override {
    MatD<3> J;
    for (int b = 0; b < 3; ++b) {
      Vec3d d = Vec3d::Zero();
      d[b] = 0.5 * step_;
      J.col(b) = (velocity(x + d, t) - velocity(x - d, t)) / step_;
    }
    return J;
  }
  std::string name() const override { return "vdb"; }

 private:
  Vec3d sample(const openvdb::Vec3SGrid& g, const Vec3d& x) const {
    const openvdb::Vec3d ijk = g.worldToIndex(openvdb::Vec3d(x[0], x[1], x[2]));
    auto acc = g.getConstAccessor();
    openvdb::Vec3f v;
    if (staggered_) v = openvdb::tools::StaggeredBoxSampler::sample(acc, ijk);
    else v = openvdb::tools::BoxSampler::sample(acc, ijk);
    return Vec3d(v[0], v[1], v[2]);
  }
  // The frame at or before t and the weight of the next one.
  size_t frame_at(double t, double* w1) const {
    *w1 = 0.0;
    if (frames_.size() == 1 && pattern_.empty()) return 0;
    const double f = std::max(0.0, t * fps_);
    const size_t k = size_t(std::floor(f));
    if (k + 1 >= frames_.size()) {
      if (k + 1 == frames_.size() && f == double(k)) return k;
      const int missing = first_ + int(std::min(k + 1, frames_.size()));
      throw Error(source_ + ": time " + std::to_string(t) + " needs frame " + std::to_string(missing) + " (" +
                  frame_path(pattern_, missing) + "), which is missing; frames " + std::to_string(first_) + " to " +
                  std::to_string(first_ + int(frames_.size()) - 1) + " were found");
    }
    *w1 = f - double(k);
    return k;
  }

  std::string source_;
  std::vector<openvdb::Vec3SGrid::Ptr> frames_;
  double fps_;
  std::string pattern_;
  int first_;
  bool staggered_ = false;
  double step_ = 0.0;
};

}  // namespace

bool is_frame_pattern(const std::string& path) { return path.find('#') != std::string::npos; }

std::string frame_path(const std::string& pattern, int frame) {
  const size_t a = pattern.find('#');
  if (a == std::string::npos) return pattern;
  size_t b = a;
  while (b < pattern.size() && pattern[b] == '#') ++b;
  if (pattern.find('#', b) != std::string::npos)
    throw Error(pattern + ": a frame pattern has one run of '#'");
  if (frame < 0) throw Error(pattern + ": frame " + std::to_string(frame) + " is negative");
  std::string num = std::to_string(frame);
  if (num.size() < b - a) num = std::string(b - a - num.size(), '0') + num;
  return pattern.substr(0, a) + num + pattern.substr(b);
}

VelocityFieldPtr<3> read_vdb_velocity(const std::string& path, const VdbVelocityParams& params) {
  std::vector<openvdb::Vec3SGrid::Ptr> frames;
  if (!is_frame_pattern(path)) {
    frames.push_back(read_frame(path, params.grid));
    return std::make_shared<VdbVelocityField>(path, std::move(frames), params.fps, "", 0);
  }
  if (!(params.fps > 0.0) || !std::isfinite(params.fps))
    throw Error(path + ": fps must be positive and finite, got " + std::to_string(params.fps));
  const std::string first = frame_path(path, params.first_frame);
  if (!std::filesystem::exists(first))
    throw Error(path + ": the first frame, " + std::to_string(params.first_frame) + " (" + first + "), is missing");
  for (int f = params.first_frame;; ++f) {
    const std::string p = frame_path(path, f);
    if (!std::filesystem::exists(p)) break;
    frames.push_back(read_frame(p, params.grid));
    if (frames.back()->getGridClass() != frames.front()->getGridClass())
      throw Error(p + ": grid class " + class_name(*frames.back()) + " differs from the first frame's (" +
                  class_name(*frames.front()) + ")");
  }
  return std::make_shared<VdbVelocityField>(path, std::move(frames), params.fps, path, params.first_frame);
}

VelocityFieldPtr<3> read_ply_velocity(const std::string& path, float radius) {
  PlyInfo info;
  PointCloud<3> cloud = read_ply<3>(path, &info, false);
  if (!cloud.has_velocity()) throw Error(path + ": vertex element lacks vx, vy, vz properties (a velocity point file)");
  if (cloud.empty()) throw Error(path + ": no points");
  if (!(radius > 0.0f)) {
    const auto it = info.comments.find("kernel_radius");
    if (it == info.comments.end())
      throw Error(path + ": no kernel radius: give one, or a 'comment kernel_radius R' in the header");
    char* end = nullptr;
    radius = std::strtof(it->second.c_str(), &end);
    if (*end != '\0' || !(radius > 0.0f) || !std::isfinite(radius))
      throw Error(path + ": comment kernel_radius '" + it->second + "' is not a positive number");
  }
  return std::make_shared<SampledField<3>>(std::move(cloud), radius);
}

void install_velocity_readers() {
  set_velocity_file_reader([](const VelocityFieldSpec& spec) -> VelocityFieldPtr<3> {
    if (spec.name == "points") return read_ply_velocity(spec.file, float(spec.points_radius));
    VdbVelocityParams vp;
    vp.grid = spec.grid;
    if (spec.fps != 0.0) vp.fps = spec.fps;
    vp.first_frame = spec.first_frame;
    return read_vdb_velocity(spec.file, vp);
  });
}

}  // namespace pbls
