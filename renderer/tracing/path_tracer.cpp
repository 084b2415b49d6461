// The unidirectional path tracer with next-event estimation and multiple
// importance sampling (Veach 1997, ch. 9), and the primary-hit integrators.
#include "render/tracing/integrator.h"

#include "integrator_kinds.h"

#include "pbls/base/error.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace pbls::render {

std::string integrator_names() { return integrator_table().list(); }

namespace {

// Light selection. Lights at infinity (environments, the sun) and finite
// lights each get half of the choices when both kinds exist; within a kind
// a light is chosen in proportion to its emitted power. One proportion
// across both kinds would need the power of an environment, which grows
// with the area it shines on (pi r^2 for a scene of radius r): a large
// floor would then starve a small key light of shadow rays.
class LightPicker {
 public:
  explicit LightPicker(const Scene& scene) {
    const auto& lights = scene.lights();
    const Box<3> b = scene.bounds();
    const float radius = b.empty() ? 1.0f : std::max(0.5f * b.extent().norm(), 1e-3f);
    std::vector<float> power(lights.size());
    double total[2] = {0.0, 0.0};
    size_t count[2] = {0, 0};
    for (size_t i = 0; i < lights.size(); ++i) {
      const float p = lights[i]->power(radius);
      power[i] = std::isfinite(p) && p > 0.0f ? p : 0.0f;
      const int kind = lights[i]->is_environment() ? 1 : 0;
      total[kind] += power[i];
      ++count[kind];
      if (kind == 1) environments_.push_back(int(i));
    }
    const double share[2] = {count[1] ? (count[0] ? 0.5 : 0.0) : 1.0, count[0] ? (count[1] ? 0.5 : 0.0) : 1.0};
    prob_.resize(lights.size());
    for (size_t i = 0; i < lights.size(); ++i) {
      const int kind = lights[i]->is_environment() ? 1 : 0;
      const double within = total[kind] > 0.0 ? power[i] / total[kind] : 1.0 / double(count[kind]);
      prob_[i] = float(share[kind] * within);
    }
    cdf_.resize(lights.size() + 1, 0.0f);
    for (size_t i = 0; i < lights.size(); ++i) cdf_[i + 1] = cdf_[i] + prob_[i];
  }
  bool empty() const { return prob_.empty(); }
  float prob(int i) const { return prob_[size_t(i)]; }
  const std::vector<int>& environments() const { return environments_; }
  /// A light with probability prob(); -1 when every light has power 0.
  int pick(float u) const {
    const float x = u * cdf_.back();
    const auto it = std::upper_bound(cdf_.begin() + 1, cdf_.end(), x);
    int i = int(it - cdf_.begin()) - 1;
    i = std::clamp(i, 0, int(prob_.size()) - 1);
    while (i > 0 && prob_[size_t(i)] == 0.0f) --i;  // u at a zero-width step
    return prob_[size_t(i)] > 0.0f ? i : -1;
  }

 private:
  std::vector<float> prob_, cdf_;
  std::vector<int> environments_;
};

// The media a path is inside (docs/tracing.md sec. 9): the dielectrics
// whose boundary it crossed inwards and not yet back out, innermost last.
// A crossing is read off the geometric normal, which points out of the
// object: a refraction with the ray and the new direction both against
// it enters, both along it leaves. Leaving removes the innermost entry of
// that material, wherever it is in the stack, so overlapping objects work
// out as well as nested ones: the segment's medium is always that of the
// object entered last and not yet left. (Only the absorption is tracked
// this way; each interface refracts with its own material's ior relative
// to vacuum.) Paths start outside every object: a camera inside a
// dielectric sees its inside unabsorbed. Deeper nesting than kDepth
// drops the extra entries, which then absorb nothing.
class MediumStack {
 public:
  static constexpr int kDepth = 8;

  bool absorbing() const { return n_ > 0 && (sigma_[size_t(n_ - 1)] > 0.0f).any(); }
  /// sigma_a of the innermost medium (zero outside every object).
  Spectrum sigma() const { return n_ > 0 ? sigma_[size_t(n_ - 1)] : Spectrum::Zero(); }

  /// Updates for a scattering event at a surface of `material` (with an
  /// interior) from direction d_in to d_out, ng the outward normal.
  void cross(int material, const Spectrum& sigma, const Vec3f& ng, const Vec3f& d_in, const Vec3f& d_out) {
    const float a = d_in.dot(ng), b = d_out.dot(ng);
    if (a < 0.0f && b < 0.0f) {
      if (n_ < kDepth) {
        material_[size_t(n_)] = material;
        sigma_[size_t(n_)] = sigma;
        ++n_;
      }
    } else if (a > 0.0f && b > 0.0f) {
      for (int i = n_ - 1; i >= 0; --i) {
        if (material_[size_t(i)] != material) continue;
        for (int j = i; j + 1 < n_; ++j) {
          material_[size_t(j)] = material_[size_t(j + 1)];
          sigma_[size_t(j)] = sigma_[size_t(j + 1)];
        }
        --n_;
        break;
      }
    }
  }

 private:
  int n_ = 0;
  std::array<int, kDepth> material_{};
  std::array<Spectrum, kDepth> sigma_{};
};

// Beer-Lambert: exp(-sigma_a dist) per channel; a channel that does not
// absorb transmits 1 even over an infinite distance (0 * inf is NaN).
Spectrum beer_lambert(const Spectrum& sigma, float dist) {
  Spectrum t;
  for (int c = 0; c < 3; ++c) t[c] = sigma[c] > 0.0f ? std::exp(-sigma[c] * dist) : 1.0f;
  return t;
}

class PathTracer final : public Integrator {
 public:
  PathTracer(const IntegratorParams& p, const Scene& scene) : p_(p), scene_(scene), lights_(scene) {}
  std::string name() const override { return "path"; }

  Spectrum li(const Ray& camera_ray, Sampler& sampler, TraceCounters& counters, FirstHit* first) const override {
    const auto& lights = scene_.lights();
    const auto& materials = scene_.materials();
    Spectrum L = Spectrum::Zero(), beta = Spectrum::Ones();
    float eta_scale = 1.0f;
    Ray ray = camera_ray;
    bool specular = true;  // the camera ray counts as a delta lobe: no MIS for what it sees
    float prev_pdf = 0.0f;
    Vec3f prev_p = ray.o;
    MediumStack media;
    for (int depth = 0;; ++depth) {
      SurfaceHit hit;
      ++counters.rays;
      const bool found = scene_.intersect(ray, &hit, &counters.march, depth == 0);
      // Every bounce draws the same four sampler dimensions, used or not,
      // so that dimensions line up across paths; the light choice and the
      // lobe choice share one 2D point.
      const Vec2f u_choice = sampler.get_2d();
      const Vec2f u_emit = sampler.get_2d();
      const Vec2f u_dir = sampler.get_2d();
      const float u_rr = sampler.get_1d();
      const float u_light = u_choice.x(), u_lobe = u_choice.y();
      // The segment just traced lies in the innermost medium.
      if (media.absorbing()) beta *= beer_lambert(media.sigma(), found ? hit.t * ray.d.norm() : kInf);

      if (!found) {
        for (int e : lights_.environments()) {
          const Light& env = *lights[size_t(e)];
          const Spectrum le = env.radiance(ray.d, Vec3f::Zero());
          const float w =
              specular ? 1.0f
                       : power_heuristic(prev_pdf, lights_.prob(e) * env.pdf(prev_p, ray.d, Vec3f::Zero(), Vec3f::Zero()));
          L += beta * le * w;
        }
        break;
      }
      const Material* m = hit.material >= 0 ? materials[size_t(hit.material)].get() : nullptr;
      if (depth == 0 && first) {
        first->normal = hit.ns;
        first->depth = hit.t;
        first->albedo = m ? m->albedo() : Spectrum::Zero();
      }
      if (hit.emitter >= 0) {
        // A BSDF-sampled ray that found an area light: weighted against the
        // density with which next-event estimation would have chosen it.
        const Light& light = *lights[size_t(hit.emitter)];
        const Spectrum le = light.radiance(ray.d, hit.ng);
        if (!is_black(le)) {
          const float w = specular ? 1.0f
                                   : power_heuristic(prev_pdf, lights_.prob(hit.emitter) *
                                                                   light.pdf(prev_p, ray.d, hit.p, hit.ng));
          L += beta * le * w;
        }
      }
      if (depth >= p_.max_depth || !m) break;

      // Two-sided surfaces (opaque materials by default, Scene::two_sided)
      // shade the side the ray arrives from; dielectrics never flip.
      Vec3f ns = hit.ns;
      if (scene_.two_sided(hit.geom_id) && hit.ng.dot(ray.d) > 0.0f) ns = -ns;
      const Frame frame(ns);
      const Vec3f wo = frame.to_local(-ray.d);
      if (wo.z() == 0.0f) break;

      if (!m->is_delta() && !lights_.empty()) {
        const int l = lights_.pick(u_light);
        if (l >= 0) {
          const float p_pick = lights_.prob(l);
          const auto ls = lights[size_t(l)]->sample(hit.p, u_emit);
          if (ls && ls->pdf > 0.0f && !is_black(ls->radiance)) {
            const Vec3f wi = frame.to_local(ls->wi);
            const Spectrum f = m->eval(wo, wi);
            if (!is_black(f)) {
              Ray shadow = std::isfinite(ls->dist) ? scene_.spawn_ray_to(hit, hit.p + ls->dist * ls->wi)
                                                   : scene_.spawn_ray(hit, ls->wi);
              shadow.time = ray.time;  // a path lives at its camera ray's instant (motion blur)
              ++counters.rays;
              if (!scene_.occluded(shadow, &counters.march)) {
                const float w = ls->delta ? 1.0f : power_heuristic(p_pick * ls->pdf, m->pdf(wo, wi));
                Spectrum contribution = beta * f * ls->radiance * (w / (p_pick * ls->pdf));
                // The shadow segment's medium: the one a path continuing
                // along ls->wi would be in (a rough dielectric's
                // transmission lobe crosses into the other side).
                MediumStack shadow_media = media;
                if (m->has_interior()) shadow_media.cross(hit.material, m->absorption(), hit.ng, ray.d, ls->wi);
                if (shadow_media.absorbing()) contribution *= beer_lambert(shadow_media.sigma(), ls->dist);
                L += contribution;
              }
            }
          }
        }
      }

      const auto bs = m->sample(wo, u_lobe, u_dir);
      if (!bs || is_black(bs->weight)) break;
      beta *= bs->weight;
      specular = bs->delta;
      prev_pdf = bs->pdf;
      prev_p = hit.p;
      // Radiance is scaled by 1/eta^2 across a refraction; Russian
      // roulette looks at the throughput without that scale, so paths
      // inside glass are not killed for it (as pbrt-v4 does).
      if (bs->eta != 1.0f) eta_scale *= bs->eta * bs->eta;
      const Vec3f d_next = frame.to_world(bs->wi).normalized();
      if (m->has_interior()) media.cross(hit.material, m->absorption(), hit.ng, ray.d, d_next);
      ray = scene_.spawn_ray(hit, d_next);
      ray.time = camera_ray.time;
      if (depth + 1 >= p_.rr_depth) {
        const float q = std::max(0.0f, 1.0f - (beta * eta_scale).maxCoeff());
        if (u_rr < q) break;
        beta /= 1.0f - q;
      }
    }
    return L;
  }

 private:
  IntegratorParams p_;
  const Scene& scene_;
  LightPicker lights_;
};

// First hit only: the shading normal mapped to [0, 1] colours, or the
// distance along the camera ray.
class PrimaryIntegrator final : public Integrator {
 public:
  PrimaryIntegrator(bool depth, const Scene& scene) : depth_(depth), scene_(scene) {}
  std::string name() const override { return depth_ ? "depth" : "normals"; }
  Spectrum li(const Ray& ray, Sampler&, TraceCounters& counters, FirstHit* first) const override {
    SurfaceHit hit;
    ++counters.rays;
    if (!scene_.intersect(ray, &hit, &counters.march, true)) return Spectrum::Zero();
    if (first) {
      first->normal = hit.ns;
      first->depth = hit.t;
      first->albedo =
          hit.material >= 0 ? scene_.materials()[size_t(hit.material)]->albedo() : Spectrum::Zero();
    }
    if (depth_) return Spectrum::Constant(hit.t);
    return 0.5f * (hit.ns.array() + 1.0f);
  }

 private:
  bool depth_;
  const Scene& scene_;
};

}  // namespace

std::unique_ptr<Integrator> make_path_tracer(const IntegratorParams& params, const Scene& scene) {
  if (params.max_depth < 0 || params.max_depth > 1024)
    throw Error("integrator: max_depth must be in [0, 1024], got " + std::to_string(params.max_depth));
  if (params.rr_depth < 1)
    throw Error("integrator: rr_depth must be at least 1, got " + std::to_string(params.rr_depth));
  return std::make_unique<PathTracer>(params, scene);
}

std::unique_ptr<Integrator> make_normals_integrator(const IntegratorParams&, const Scene& scene) {
  return std::make_unique<PrimaryIntegrator>(false, scene);
}

std::unique_ptr<Integrator> make_depth_integrator(const IntegratorParams&, const Scene& scene) {
  return std::make_unique<PrimaryIntegrator>(true, scene);
}

std::unique_ptr<Integrator> make_integrator(const IntegratorParams& params, const Scene& scene) {
  const auto* kind = integrator_table().find(params.type);
  if (!kind) throw Error("unknown integrator '" + params.type + "'; valid: " + integrator_names());
  return kind->read.make(params, scene);
}

}  // namespace pbls::render
