#include "pbls/evolution/velocity_field.h"

#include "pbls/base/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <numbers>
#include <sstream>

namespace pbls {

namespace {

constexpr double kPi = std::numbers::pi;

void check_period(const std::string& field, double period) {
  if (!(period > 0.0) || !std::isfinite(period)) {
    std::ostringstream os;
    os << field << " field: period must be positive and finite, got " << period;
    throw Error(os.str());
  }
}

}  // namespace

// ------------------------------------------------------------- rotation ----

template <int D>
RotationField<D>::RotationField(const VecD<D>& center, double period, const Vec3d& axis) : c_(center) {
  check_period("rotation", period);
  if (!center.allFinite()) throw Error("rotation field: centre must be finite");
  omega_ = 2.0 * kPi / period;
  if constexpr (D == 2) {
    J_ << 0.0, -omega_, omega_, 0.0;
  } else {
    const double n = axis.norm();
    if (!(n > 0.0) || !axis.allFinite()) throw Error("rotation field: axis must be a finite non-zero vector");
    const Vec3d a = axis / n;
    // u = omega a x (x - c) = omega [a]_x (x - c).
    J_ << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
    J_ *= omega_;
  }
}

template <int D>
VecD<D> RotationField<D>::velocity(const VecD<D>& x, double) const {
  return J_ * (x - c_);
}

template <int D>
MatD<D> RotationField<D>::jacobian(const VecD<D>&, double) const {
  return J_;
}

// -------------------------------------------------------------- enright ----

EnrightField::EnrightField(double period) : T_(period) { check_period("enright", period); }

Vec3d EnrightField::velocity(const Vec3d& p, double t) const {
  const double c = std::cos(kPi * t / T_);
  const double sx = std::sin(kPi * p.x()), sy = std::sin(kPi * p.y()), sz = std::sin(kPi * p.z());
  const double s2x = std::sin(2 * kPi * p.x()), s2y = std::sin(2 * kPi * p.y()), s2z = std::sin(2 * kPi * p.z());
  return Vec3d(2.0 * sx * sx * s2y * s2z * c, -s2x * sy * sy * s2z * c, -s2x * s2y * sz * sz * c);
}

MatD<3> EnrightField::jacobian(const Vec3d& p, double t) const {
  const double c = std::cos(kPi * t / T_);
  const double sx = std::sin(kPi * p.x()), sy = std::sin(kPi * p.y()), sz = std::sin(kPi * p.z());
  const double s2x = std::sin(2 * kPi * p.x()), s2y = std::sin(2 * kPi * p.y()), s2z = std::sin(2 * kPi * p.z());
  const double c2x = std::cos(2 * kPi * p.x()), c2y = std::cos(2 * kPi * p.y()), c2z = std::cos(2 * kPi * p.z());
  // d/dx sin^2(pi x) = pi sin(2 pi x); d/dx sin(2 pi x) = 2 pi cos(2 pi x).
  MatD<3> J;
  J(0, 0) = 2.0 * kPi * s2x * s2y * s2z;
  J(0, 1) = 2.0 * sx * sx * 2.0 * kPi * c2y * s2z;
  J(0, 2) = 2.0 * sx * sx * s2y * 2.0 * kPi * c2z;
  J(1, 0) = -2.0 * kPi * c2x * sy * sy * s2z;
  J(1, 1) = -s2x * kPi * s2y * s2z;
  J(1, 2) = -s2x * sy * sy * 2.0 * kPi * c2z;
  J(2, 0) = -2.0 * kPi * c2x * s2y * sz * sz;
  J(2, 1) = -s2x * 2.0 * kPi * c2y * sz * sz;
  J(2, 2) = -s2x * s2y * kPi * s2z;
  return J * c;
}

// --------------------------------------------------------------- vortex ----

VortexField::VortexField(double period) : T_(period) { check_period("vortex", period); }

VecD<2> VortexField::velocity(const VecD<2>& p, double t) const {
  const double c = std::cos(kPi * t / T_);
  const double sx = std::sin(kPi * p.x()), sy = std::sin(kPi * p.y());
  return VecD<2>(sx * sx * std::sin(2 * kPi * p.y()) * c, -sy * sy * std::sin(2 * kPi * p.x()) * c);
}

MatD<2> VortexField::jacobian(const VecD<2>& p, double t) const {
  const double c = std::cos(kPi * t / T_);
  const double sx = std::sin(kPi * p.x()), sy = std::sin(kPi * p.y());
  const double s2x = std::sin(2 * kPi * p.x()), s2y = std::sin(2 * kPi * p.y());
  MatD<2> J;
  J(0, 0) = kPi * s2x * s2y;
  J(0, 1) = sx * sx * 2.0 * kPi * std::cos(2 * kPi * p.y());
  J(1, 0) = -sy * sy * 2.0 * kPi * std::cos(2 * kPi * p.x());
  J(1, 1) = -kPi * s2y * s2x;
  return J * c;
}

// -------------------------------------------------------------- sampled ----

template <int D>
SampledField<D>::SampledField(PointCloud<D> cloud, float radius, const FitParams& fit) : radius_(radius) {
  if (!(radius > 0.0f) || !std::isfinite(radius)) {
    std::ostringstream os;
    os << "sampled velocity field: kernel radius must be positive and finite, got " << radius;
    throw Error(os.str());
  }
  if (!cloud.has_velocity()) throw Error("sampled velocity field: the point cloud carries no velocities");
  if (cloud.empty()) throw Error("sampled velocity field: the point cloud is empty");
  cloud.validate("sampled velocity field");
  cloud_ = std::move(cloud);
  float cell = radius;
  if (cloud_.has_radius())
    for (float r : cloud_.radius) cell = std::max(cell, r);
  grid_.sort(cloud_, cell);
  const size_t n = cloud_.size();
  for (auto& f : fits_) f.resize(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 512), [&](const tbb::blocked_range<size_t>& range) {
    Fitter<D> fitter(cloud_, grid_, fit);
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const float r = cloud_.has_radius() ? cloud_.radius[i] : radius_;
      for (int k = 0; k < D; ++k) fits_[k][i] = fitter.fit_at(cloud_.position(i), r, cloud_.velocity[k].data()).q;
    }
  });
}

template <int D>
void SampledField<D>::blend(const VecD<D>& xd, VecD<D>* u, MatD<D>* J) const {
  const Vec<D> x = xd.template cast<float>();
  double W = 0.0;
  VecD<D> U = VecD<D>::Zero();
  MatD<D> G = MatD<D>::Zero();
  grid_.for_each_range(x, grid_.cell_size(), [&](uint32_t b, uint32_t e) {
    for (uint32_t i = b; i < e; ++i) {
      const float r = cloud_.has_radius() ? cloud_.radius[i] : radius_;
      const float d2 = dist2_to(cloud_, i, x);
      if (d2 >= r * r) continue;
      const double w = wendland_q(double(std::sqrt(d2)) / double(r));
      Vec<D> d;
      for (int k = 0; k < D; ++k) d[k] = x[k] - cloud_.pos[k][i];
      for (int k = 0; k < D; ++k) {
        U[k] += w * double(fits_[k][i].value(d));
        if (J) G.row(k) += w * fits_[k][i].gradient(d).template cast<double>().transpose();
      }
      W += w;
    }
  });
  if (W > 0.0) {
    U /= W;
    G /= W;
  }
  if (u) *u = U;
  if (J) *J = G;
}

template <int D>
VecD<D> SampledField<D>::velocity(const VecD<D>& x, double) const {
  VecD<D> u;
  blend(x, &u, nullptr);
  return u;
}

template <int D>
MatD<D> SampledField<D>::jacobian(const VecD<D>& x, double) const {
  MatD<D> J;
  blend(x, nullptr, &J);
  return J;
}

// -------------------------------------------------------------- factory ----

namespace {

// Parameters of the rotation are errors for the other fields: a misspelt
// field name must not pass with a centre it ignores.
void no_rotation_keys(const VelocityFieldSpec& spec) {
  for (const auto& [key, values] : {std::pair{"center", &spec.center}, std::pair{"axis", &spec.axis}})
    if (!values->empty())
      throw Error("velocity field '" + spec.name + "': parameter '" + key + "' does not apply to this field");
}

// File parameters are errors for the analytic fields, and the reverse.
void no_file_keys(const VelocityFieldSpec& spec) {
  const bool any = !spec.file.empty() || !spec.grid.empty() || spec.fps != 0.0 || spec.first_frame != 0 ||
                   spec.points_radius != 0.0;
  if (any)
    throw Error("velocity field '" + spec.name +
                "': parameters 'file', 'grid', 'fps', 'first_frame' and 'points_radius' apply to the vdb and points "
                "fields only");
}

std::atomic<VelocityFileReader> g_file_reader{nullptr};

VelocityFieldPtr<3> make_from_file(const VelocityFieldSpec& spec) {
  no_rotation_keys(spec);
  if (spec.period != 0.0)
    throw Error("velocity field '" + spec.name + "': parameter 'period' does not apply to this field");
  if (spec.file.empty()) throw Error("velocity field '" + spec.name + "': parameter 'file' is required");
  if (spec.name == "points" && (!spec.grid.empty() || spec.fps != 0.0 || spec.first_frame != 0))
    throw Error("velocity field 'points': parameters 'grid', 'fps' and 'first_frame' apply to vdb only");
  if (spec.name == "vdb" && spec.points_radius != 0.0)
    throw Error("velocity field 'vdb': parameter 'points_radius' applies to points only");
  const VelocityFileReader reader = g_file_reader.load();
  if (!reader)
    throw Error("velocity field '" + spec.name + "': no file reader installed (pbls::io's install_velocity_readers)");
  return reader(spec);
}

template <int D>
VelocityFieldPtr<D> make_rotation(const VelocityFieldSpec& spec) {
  no_file_keys(spec);
  check_period("rotation", spec.period);
  VecD<D> c = VecD<D>::Zero();
  if (!spec.center.empty()) {
    if (spec.center.size() != size_t(D))
      throw Error("velocity field 'rotation': center needs " + std::to_string(D) + " numbers, got " +
                  std::to_string(spec.center.size()));
    for (int k = 0; k < D; ++k) c[k] = spec.center[size_t(k)];
  }
  Vec3d axis(0, 0, 1);
  if (!spec.axis.empty()) {
    if (D != 3) throw Error("velocity field 'rotation': parameter 'axis' does not apply to this field");
    if (spec.axis.size() != 3)
      throw Error("velocity field 'rotation': axis needs 3 numbers, got " + std::to_string(spec.axis.size()));
    axis = Vec3d(spec.axis[0], spec.axis[1], spec.axis[2]);
  }
  return std::make_shared<RotationField<D>>(c, spec.period, axis);
}

VelocityFieldPtr<3> make_enright(const VelocityFieldSpec& spec) {
  no_rotation_keys(spec);
  no_file_keys(spec);
  if (spec.period != 0.0) check_period(spec.name, spec.period);
  return std::make_shared<EnrightField>(spec.period > 0.0 ? spec.period : 3.0);
}

VelocityFieldPtr<2> make_vortex(const VelocityFieldSpec& spec) {
  no_rotation_keys(spec);
  no_file_keys(spec);
  if (spec.period != 0.0) check_period(spec.name, spec.period);
  return std::make_shared<VortexField>(spec.period > 0.0 ? spec.period : 8.0);
}

template <int D>
auto maker(const VelocityFieldMakers& m) {
  if constexpr (D == 2) return m.d2;
  else return m.d3;
}

}  // namespace

const TypeTable<VelocityFieldMakers>& velocity_field_types() {
  static const TypeTable<VelocityFieldMakers> table(
      "velocity field",
      {{"rotation", "rigid rotation about center (3D: about the axis through it), one turn per period",
        {make_rotation<2>, make_rotation<3>}},
       {"enright", "Enright's 3D deformation test, reversing at period / 2 (default period 3)",
        {nullptr, make_enright}},
       {"vortex", "the 2D single vortex, reversing at period / 2 (default period 8)", {make_vortex, nullptr}},
       {"vdb", "an OpenVDB vector grid: file (one .vdb, or a pattern with #### per frame), grid, fps, first_frame",
        {nullptr, make_from_file}},
       {"points", "velocities at PLY points (vx vy vz), MLS-interpolated: file, points_radius",
        {nullptr, make_from_file}}});
  return table;
}

void set_velocity_file_reader(VelocityFileReader reader) { g_file_reader.store(reader); }

template <int D>
std::string velocity_field_names() {
  std::string names;
  for (const auto& e : velocity_field_types().entries())
    if (maker<D>(e.read)) names += (names.empty() ? "" : ", ") + e.name;
  return names;
}

template <int D>
VelocityFieldPtr<D> make_velocity_field(const VelocityFieldSpec& spec) {
  const auto* entry = velocity_field_types().find(spec.name);
  if (!entry) throw Error("unknown velocity field '" + spec.name + "'; valid: " + velocity_field_names<D>());
  const auto make = maker<D>(entry->read);
  if (!make) {
    const bool three = maker<3>(entry->read) != nullptr;
    throw Error("velocity field '" + spec.name + "' is " + (three ? "three" : "two") + "-dimensional; in " +
                std::to_string(D) + "D use: " + velocity_field_names<D>());
  }
  return make(spec);
}

template VelocityFieldPtr<2> make_velocity_field<2>(const VelocityFieldSpec&);
template VelocityFieldPtr<3> make_velocity_field<3>(const VelocityFieldSpec&);
template std::string velocity_field_names<2>();
template std::string velocity_field_names<3>();

// ----------------------------------------------------------- integrators ----

Integrator parse_integrator(const std::string& name) {
  if (name == "euler") return Integrator::Euler;
  if (name == "ssp_rk3" || name == "rk3") return Integrator::SspRk3;
  if (name == "rk4") return Integrator::Rk4;
  throw Error("unknown time integrator '" + name + "'; valid: euler, ssp_rk3 (rk3), rk4");
}

const char* to_string(Integrator i) {
  switch (i) {
    case Integrator::Euler: return "euler";
    case Integrator::SspRk3: return "ssp_rk3";
    case Integrator::Rk4: return "rk4";
  }
  return "?";
}

int integrator_order(Integrator i) {
  switch (i) {
    case Integrator::Euler: return 1;
    case Integrator::SspRk3: return 3;
    case Integrator::Rk4: return 4;
  }
  return 0;
}

namespace {

// One explicit RK step of y' = f(y, t) for any state type with + and scalar *.
// SSP-RK3 in Shu-Osher form (Shu and Osher 1988, eq. 2.18):
//   y1 = y + dt f(y, t);  y2 = 3/4 y + 1/4 (y1 + dt f(y1, t + dt));
//   y' = 1/3 y + 2/3 (y2 + dt f(y2, t + dt/2)).
template <class State, class F>
State rk_step(Integrator scheme, const State& y, double t, double dt, F&& f) {
  switch (scheme) {
    case Integrator::Euler: return State(y + dt * f(y, t));
    case Integrator::SspRk3: {
      const State y1 = y + dt * f(y, t);
      const State y2 = 0.75 * y + 0.25 * (y1 + dt * f(y1, t + dt));
      return State((1.0 / 3.0) * y + (2.0 / 3.0) * (y2 + dt * f(y2, t + 0.5 * dt)));
    }
    case Integrator::Rk4: {
      const State k1 = f(y, t);
      const State k2 = f(State(y + 0.5 * dt * k1), t + 0.5 * dt);
      const State k3 = f(State(y + 0.5 * dt * k2), t + 0.5 * dt);
      const State k4 = f(State(y + dt * k3), t + dt);
      return State(y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
    }
  }
  return y;
}

}  // namespace

template <int D>
VecD<D> advance_point(const VelocityField<D>& field, Integrator scheme, const VecD<D>& x, double t, double dt) {
  return rk_step(scheme, x, t, dt, [&](const VecD<D>& y, double s) { return field.velocity(y, s); });
}

template <int D>
void advance_point_normal(const VelocityField<D>& field, Integrator scheme, VecD<D>& x, VecD<D>& n, double t,
                          double dt) {
  // Packed by hand: Eigen's head/tail on this small fixed vector trips a
  // GCC 12 -Warray-bounds false positive under AVX.
  using State = Eigen::Matrix<double, 2 * D, 1>;
  State y;
  for (int k = 0; k < D; ++k) {
    y[k] = x[k];
    y[D + k] = n[k];
  }
  const State r = rk_step(scheme, y, t, dt, [&](const State& s, double time) {
    VecD<D> p, m;
    for (int k = 0; k < D; ++k) {
      p[k] = s[k];
      m[k] = s[D + k];
    }
    const VecD<D> u = field.velocity(p, time);
    const VecD<D> dn = -(field.jacobian(p, time).transpose() * m);
    State out;
    for (int k = 0; k < D; ++k) {
      out[k] = u[k];
      out[D + k] = dn[k];
    }
    return out;
  });
  for (int k = 0; k < D; ++k) {
    x[k] = r[k];
    n[k] = r[D + k];
  }
  const double len = n.norm();
  if (len > 0.0) n /= len;
}

template VecD<2> advance_point(const VelocityField<2>&, Integrator, const VecD<2>&, double, double);
template VecD<3> advance_point(const VelocityField<3>&, Integrator, const VecD<3>&, double, double);
template void advance_point_normal(const VelocityField<2>&, Integrator, VecD<2>&, VecD<2>&, double, double);
template void advance_point_normal(const VelocityField<3>&, Integrator, VecD<3>&, VecD<3>&, double, double);

template class RotationField<2>;
template class RotationField<3>;
template class SampledField<2>;
template class SampledField<3>;

}  // namespace pbls
