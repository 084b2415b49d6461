#include "pbls/mesh/convert.h"
#include "pbls/base/timing.h"

#include "pbls/base/error.h"
#include "pbls/base/format.h"
#include "pbls/base/memory.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace pbls {

namespace {


void check_params(const MeshConvertParams& p) {
  auto fail = [](const std::string& m) { throw Error("mesh conversion: " + m); };
  if (!(p.spacing >= 0.0) || !std::isfinite(p.spacing)) fail("spacing must be positive (or 0 to choose it)");
  if (!(p.radius_factor >= 1.0 && p.radius_factor <= 8.0)) fail("radius factor must be in [1, 8]");
  if (!(p.sampling.band > 0.0 && p.sampling.band <= 1e6)) fail("band must be positive (units of the spacing)");
  if (!(p.sampling.offset >= 0.0 && p.sampling.offset < 1.0)) fail("offset must be in [0, 1) spacings");
  if (!(p.sampling.jitter >= 0.0 && p.sampling.jitter <= 1.0)) fail("jitter must be in [0, 1]");
}

// The samples of one spacing H, before any value is known.
struct Sampling {
  SizingField sizing;
  MeshSamples surface, band;
  double t_sizing = 0.0, t_surface = 0.0, t_band = 0.0;
};

Sampling sample_all(const TriangleMesh& mesh, const FaceAdjacency& adj, const TriangleBvh& bvh,
                    const MeshConvertParams& params, double H) {
  Sampling s;
  auto t0 = Clock::now();
  SizingParams sp = params.sizing;
  sp.spacing = H;
  s.sizing = SizingField(mesh, adj, sp);
  s.t_sizing = seconds_since(t0);
  t0 = Clock::now();
  s.surface = sample_surface(mesh, adj, s.sizing, params.sampling);
  s.t_surface = seconds_since(t0);
  t0 = Clock::now();
  s.band = band_candidates(mesh, bvh, s.sizing, params.sampling);
  s.t_band = seconds_since(t0);
  return s;
}

// Number of points a conversion at spacing H keeps: surface samples plus
// band candidates within the band (distances only, no signs).
size_t count_points(const TriangleMesh& mesh, const FaceAdjacency& adj, const MeshDistance& md,
                    const MeshConvertParams& params, double H) {
  const Sampling s = sample_all(mesh, adj, md.bvh(), params, H);
  if (params.sampling.volume) return s.surface.size() + s.band.size();
  const double W = params.sampling.band * H, W2 = W * W;
  const size_t chunk = 4096, nchunks = (s.band.size() + chunk - 1) / chunk;
  std::vector<size_t> kept(nchunks, 0);
  tbb::parallel_for(size_t(0), nchunks, [&](size_t c) {
    for (size_t i = c * chunk; i < std::min(s.band.size(), (c + 1) * chunk); ++i)
      kept[c] += md.closest(s.band.pos[i].cast<double>(), W2).dist2 < W2;
  });
  size_t n = s.surface.size();
  for (size_t k : kept) n += k;
  return n;
}

uint64_t fnv1a(uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string params_text(const MeshConvertParams& p) {
  std::ostringstream os;
  os.precision(17);
  os << "pbls-mesh-convert-1;spacing=" << p.spacing << ";points=" << p.points << ";radius_factor=" << p.radius_factor
     << ";levels=" << p.sizing.levels << ";sharp=" << p.sizing.sharp_angle_deg
     << ";boundaries=" << p.sizing.refine_boundaries << ";curvature=" << p.sizing.curvature_spacing << "," << p.sizing.curvature_radius
     << ";grading=" << p.sizing.grading << ";offset=" << p.sampling.offset << ";thin=" << p.sampling.thin_vertices
     << ";band=" << p.sampling.band << ";volume=" << p.sampling.volume << ";jitter=" << p.sampling.jitter
     << ";seed=" << p.sampling.seed << ";sign=" << to_string(p.sign) << ";order=" << p.winding.order
     << ";beta=" << p.winding.beta << ";degenerate=" << p.repair.degenerate_tolerance
     << ";nesting=" << p.repair.nesting_samples << ";fit=" << p.fit.min_neighbors << "," << p.fit.max_radius_factor
     << "," << p.fit.growth << "," << p.fit.pivot_tolerance;
  return os.str();
}

std::string number_text(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return buf;
}

}  // namespace

double resolve_spacing(const TriangleMesh& mesh, const MeshDistance& md, const MeshConvertParams& params,
                       int* iterations) {
  check_params(params);
  if (iterations) *iterations = 0;
  if (params.spacing > 0.0) return params.spacing;
  const BoxD box = mesh.bounds();
  if (params.points == 0) return box.sizes().norm() / 100.0;
  const double target = double(params.points);
  const double band = params.sampling.band;
  // First guess from the uniform case: about 3 surface points per H^2 of
  // area (a sample and two offsets) plus 2 band H / H^3 per unit area of
  // band; or the box volume over H^3.
  double H = params.sampling.volume ? std::cbrt(box.volume() / target)
                                    : std::sqrt(mesh.total_area() * (3.0 + 2.0 * band) / target);
  if (!(H > 0.0) || !std::isfinite(H)) H = box.sizes().norm() / 100.0;
  const FaceAdjacency adj = face_adjacency(mesh);
  double slope = params.sampling.volume ? 3.0 : 2.0;  // d log N / d log(1/H)
  double best_h = H, best_err = std::numeric_limits<double>::infinity();
  double prev_h = 0.0, prev_n = 0.0;
  for (int it = 0; it < 6; ++it) {
    const double n = double(count_points(mesh, adj, md, params, H));
    if (iterations) *iterations = it + 1;
    const double err = std::abs(std::log(n / target));
    if (err < best_err) best_err = err, best_h = H;
    if (std::abs(n / target - 1.0) < 0.03) break;
    if (prev_n > 0.0 && prev_h != H && n != prev_n)
      slope = std::clamp(-std::log(n / prev_n) / std::log(H / prev_h), 1.0, 4.0);
    prev_h = H;
    prev_n = n;
    H *= std::exp(std::log(n / target) / slope);
  }
  return best_h;
}

PlyInfo MeshConversion::ply_info() const {
  PlyInfo info;
  info.comments["kernel_radius"] = number_text(stats.kernel_radius);
  info.comments["spacing"] = number_text(stats.spacing);
  info.comments["finest_spacing"] = number_text(stats.finest_spacing);
  info.comments["points"] = std::to_string(stats.points);
  if (!report.source.empty()) {
    std::string name = std::filesystem::path(report.source).filename().string();
    for (char& c : name)
      if (c == '\n' || c == '\r') c = '_';
    info.comments["source"] = name;
  }
  return info;
}

MeshConversion convert_mesh(const TriangleMesh& mesh, const MeshConvertParams& params, const MeshReport& report) {
  check_params(params);
  if (mesh.empty()) throw Error("mesh conversion: the mesh has no faces");
  MeshConversion out;
  out.report = report;
  auto t0 = Clock::now();
  const MeshDistance md(mesh, params.winding);
  out.times.bvh = seconds_since(t0);

  const double H = resolve_spacing(mesh, md, params, &out.stats.budget_iterations);
  {
    // Refused before any sample is made when the points cannot fit: the
    // uniform-case count of resolve_spacing's first guess (3 surface
    // points per H^2 of area plus 2 band H / H^3 per unit area of band; the
    // box volume over H^3 for volume sampling), 128 bytes a point as for a
    // point budget (scene_shapes.cpp). A point budget has already been
    // checked by its reader and resolved to a spacing that meets it.
    const double n = params.sampling.volume
                         ? mesh.bounds().volume() / (H * H * H)
                         : mesh.total_area() * (3.0 + 2.0 * params.sampling.band) / (H * H);
    const double bytes = n * 128.0;
    check_memory("mesh conversion: a spacing of " + format_number(H) + " (about " + format_number(n) + " points)",
                 bytes >= 1.8e19 ? UINT64_MAX : uint64_t(bytes), "128 bytes a point for the conversion, the fits and the grid");
  }
  const FaceAdjacency adj = face_adjacency(mesh);
  Sampling s = sample_all(mesh, adj, md.bvh(), params, H);
  out.times.sizing = s.t_sizing;
  out.times.surface = s.t_surface;
  out.times.band = s.t_band;
  out.stats.spacing = H;
  out.stats.finest_spacing = s.sizing.finest();
  out.stats.kernel_radius = params.radius_factor * H;
  out.stats.sizing = s.sizing.stats();
  out.stats.candidates = s.band.size();

  // Distance and sign of every point, in fixed chunks joined in order.
  t0 = Clock::now();
  const double W = params.sampling.band * H;
  const bool band_test = !params.sampling.volume;
  const size_t ns = s.surface.size(), total = ns + s.band.size();
  struct Part {
    std::vector<Vec3f> pos;
    std::vector<float> value, spacing;
    std::vector<SampleKind> kind;
  };
  const size_t chunk = 2048, nchunks = (total + chunk - 1) / chunk;
  std::vector<Part> parts(nchunks);
  const bool reuse_signs = params.sign == SignMethod::Winding && md.integer_winding();
  tbb::parallel_for(size_t(0), nchunks, [&](size_t c) {
    Part& part = parts[c];
    // Consecutive points are near each other (sample and offsets, octree
    // order), so the previous distance plus the gap bounds the next one,
    // and on a mesh with integer winding numbers a point inside a recent
    // point's empty ball has its sign (MeshDistance::integer_winding). Both
    // shortcuts give exactly what the full queries would; chunks are fixed,
    // so the work done does not depend on the threads either.
    // Eight: a sample and its two offsets, or the few leaves of an octree
    // cell, are the neighbours worth trying; more costs more than it saves.
    constexpr int kRecent = 8;
    struct Known {
      Vec3d p;
      double d;
      bool inside;
    } recent[kRecent];
    int n_recent = 0, next = 0;
    Vec3d prev_p = Vec3d::Zero();
    double prev_d = -1.0;
    for (size_t i = c * chunk; i < std::min(total, (c + 1) * chunk); ++i) {
      const MeshSamples& src = i < ns ? s.surface : s.band;
      const size_t j = i < ns ? i : i - ns;
      const SampleKind kind = src.kind[j];
      const Vec3f& pf = src.pos[j];
      float value = 0.0f;
      if (kind == SampleKind::Offset || kind == SampleKind::Band) {
        // The distance of the stored (float) position, so value and position agree.
        const Vec3d p = pf.cast<double>();
        // Upper bounds on the squared distance: the previous point's plus the
        // gap (widened by a relative 1e-9 so rounding cannot exclude the
        // answer), and for a band point the band itself, beyond which it is
        // dropped anyway.
        double neighbour2 = std::numeric_limits<double>::infinity();
        if (prev_d >= 0.0) {
          const double bound = (prev_d + (p - prev_p).norm()) * (1.0 + 1e-9) + 1e-300;
          neighbour2 = bound * bound;
        }
        const bool band_point = kind == SampleKind::Band && band_test;
        TriangleBvh::Closest cl = md.closest(p, band_point ? std::min(neighbour2, W * W) : neighbour2);
        if (!(cl.dist2 < std::numeric_limits<double>::infinity())) {
          if (band_point && !(neighbour2 < W * W)) continue;  // nothing within the band
          cl = md.closest(p);
        }
        const double d = cl.distance();
        prev_p = p;
        prev_d = d;
        if (band_point && !(d < W)) continue;
        if (d > 0.0) {
          int known = -1;
          if (reuse_signs)
            for (int r = 0; r < n_recent && known < 0; ++r)
              if ((p - recent[r].p).norm() < 0.999 * std::max(recent[r].d, d)) known = r;
          bool inside;
          if (known >= 0) {
            inside = recent[known].inside;
          } else {
            inside = params.sign == SignMethod::Winding ? md.winding_number(p) > 0.5 : md.inside_by_pseudo_normal(p, cl);
            recent[next] = {p, d, inside};
            next = (next + 1) % kRecent;
            n_recent = std::min(n_recent + 1, kRecent);
          }
          value = float(inside ? -d : d);
        }
      }
      part.pos.push_back(pf);
      part.value.push_back(value);
      part.spacing.push_back(src.spacing[j]);
      part.kind.push_back(kind);
    }
  });
  size_t n = 0;
  for (const Part& p : parts) n += p.pos.size();
  PointCloud<3>& cloud = out.cloud;
  cloud.reserve(n);
  cloud.radius.reserve(n);
  const float F = float(params.radius_factor);
  for (const Part& p : parts) {
    for (size_t i = 0; i < p.pos.size(); ++i) {
      for (int k = 0; k < 3; ++k) cloud.pos[size_t(k)].push_back(p.pos[i][k]);
      cloud.value.push_back(p.value[i]);
      cloud.radius.push_back(F * p.spacing[i]);
      ++out.stats.by_kind[size_t(p.kind[i])];
      out.stats.inside += p.value[i] < 0.0f;
      ++out.stats.by_level[size_t(s.sizing.level_of(double(p.spacing[i])))];
    }
  }
  out.times.distance = seconds_since(t0);
  out.stats.points = n;
  out.level_set_params.radius = float(out.stats.kernel_radius);
  out.level_set_params.fit = params.fit;
  return out;
}

MeshConversion convert_mesh_file(const std::string& path, const MeshConvertParams& params,
                                 TriangleMesh* repaired) {
  check_params(params);
  MeshReport report;
  auto t0 = Clock::now();
  TriangleMesh mesh = read_mesh(path, &report);
  const double t_load = seconds_since(t0);
  t0 = Clock::now();
  repair_mesh(mesh, report, params.repair);
  const double t_validate = seconds_since(t0);
  MeshConversion out = convert_mesh(mesh, params, report);
  out.times.load = t_load;
  out.times.validate = t_validate;
  if (repaired) *repaired = std::move(mesh);
  return out;
}

std::string mesh_conversion_key(const std::string& path, const MeshConvertParams& params) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot read mesh: cannot open the file");
  uint64_t h = 0xcbf29ce484222325ull;
  std::vector<char> buf(1 << 16);
  while (f) {
    f.read(buf.data(), std::streamsize(buf.size()));
    h = fnv1a(h, buf.data(), size_t(f.gcount()));
  }
  const std::string text = params_text(params);
  h = fnv1a(h, text.data(), text.size());
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

LevelSet<3> level_set_from_mesh(const std::string& path, const MeshConvertParams& params,
                                const std::string& cache_dir, MeshConversion* info) {
  namespace fs = std::filesystem;
  fs::path cached;
  if (!cache_dir.empty()) {
    cached = fs::path(cache_dir) / (fs::path(path).stem().string() + "-" + mesh_conversion_key(path, params) + ".ply");
    if (fs::exists(cached)) {
      PlyInfo pi;
      PointCloud<3> cloud = read_ply<3>(cached.string(), &pi);
      const auto it = pi.comments.find("kernel_radius");
      if (it == pi.comments.end()) throw Error(cached.string() + ": cached cloud has no kernel_radius comment");
      LevelSetParams lp;
      lp.radius = std::stof(it->second);
      lp.fit = params.fit;
      const auto t0 = Clock::now();
      const size_t n = cloud.size();
      LevelSet<3> ls(std::move(cloud), lp);
      if (info) {
        *info = MeshConversion{};
        info->cache_file = cached.string();
        info->report.source = path;
        info->stats.kernel_radius = lp.radius;
        info->stats.points = n;
        info->times.level_set = seconds_since(t0);
        info->level_set_params = lp;
        info->cached = true;
      }
      return ls;
    }
  }
  MeshConversion conv = convert_mesh_file(path, params);
  if (!cached.empty()) {
    conv.cache_file = cached.string();
    try {
      fs::create_directories(cached.parent_path());
      write_ply(cached.string(), conv.cloud, conv.ply_info());
    } catch (const std::exception& e) {
      // The conversion is good; only a later load will not find it.
      conv.cache_error = e.what();
    }
  }
  const auto t0 = Clock::now();
  LevelSet<3> ls(std::move(conv.cloud), conv.level_set_params);
  conv.times.level_set = seconds_since(t0);
  conv.cloud = PointCloud<3>{};
  if (info) *info = std::move(conv);
  return ls;
}

}  // namespace pbls
