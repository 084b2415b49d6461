/// @file velocity_field.h
/// @brief Velocity fields that move a point-based level set (thesis sec. 4.1),
/// and the explicit Runge-Kutta schemes that integrate point trajectories.
///
/// Analytic fields (formulas in docs/reference-tests.md sec. 2 to 4):
///  - `rotation`: rigid rotation u = omega a x (x - c) (2D: about c; 3D: about
///    the axis a through c), omega = 2 pi / period;
///  - `enright` (3D): Enright, Fedkiw, Ferziger and Mitchell (2002), "A hybrid
///    particle level set method", eq. for the deformation test:
///      u =  2 sin^2(pi x) sin(2 pi y) sin(2 pi z) cos(pi t / T)
///      v = -sin(2 pi x) sin^2(pi y) sin(2 pi z) cos(pi t / T)
///      w = -sin(2 pi x) sin(2 pi y) sin^2(pi z) cos(pi t / T);
///  - `vortex` (2D): the single vortex of Bell, Colella and Glaz (1989) as
///    used by Enright et al.: u = sin^2(pi x) sin(2 pi y) cos(pi t / T),
///    v = -sin^2(pi y) sin(2 pi x) cos(pi t / T).
/// All three are divergence free; the last two reverse at t = T/2, so the
/// exact solution returns to the initial shape at t = T.
///
/// A sampled field holds velocities at scattered points and interpolates
/// them the way the level set interpolates distances: an MLS quadratic fit per
/// component at every sample (mls.h), blended by Dolbow's weighted average
/// (eq. 2.9); the Jacobian is the same average of the fits' gradients
/// (eq. 2.11, weight derivatives ignored).
///
/// Every field also returns its Jacobian J_ab = d u_a / d x_b, which the
/// advection needs to carry surface normals: a material normal obeys
/// dn/dt = -J^T n (the normal of a material surface transforms by the inverse
/// transpose of the deformation gradient).
#pragma once

#include "pbls/core/level_set.h"
#include "pbls/base/type_table.h"

#include <memory>
#include <string>
#include <vector>

namespace pbls {

template <int D>
using MatD = Eigen::Matrix<double, D, D>;

template <int D>
class VelocityField {
 public:
  virtual ~VelocityField() = default;
  virtual VecD<D> velocity(const VecD<D>& x, double t) const = 0;
  /// J_ab = d u_a / d x_b at (x, t).
  virtual MatD<D> jacobian(const VecD<D>& x, double t) const = 0;
  virtual std::string name() const = 0;
};

template <int D>
using VelocityFieldPtr = std::shared_ptr<const VelocityField<D>>;

/// Rigid rotation with angular velocity 2 pi / period (counter-clockwise
/// about +z in 2D and about `axis` in 3D by the right-hand rule).
template <int D>
class RotationField : public VelocityField<D> {
 public:
  RotationField(const VecD<D>& center, double period, const Vec3d& axis = Vec3d(0, 0, 1));
  VecD<D> velocity(const VecD<D>& x, double t) const override;
  MatD<D> jacobian(const VecD<D>& x, double t) const override;
  std::string name() const override { return "rotation"; }
  double omega() const { return omega_; }

 private:
  VecD<D> c_;
  double omega_;
  MatD<D> J_;  // constant: u = J (x - c)
};

/// Enright's 3D deformation field with period T (the shape returns at t = T).
class EnrightField : public VelocityField<3> {
 public:
  explicit EnrightField(double period = 3.0);
  Vec3d velocity(const Vec3d& x, double t) const override;
  MatD<3> jacobian(const Vec3d& x, double t) const override;
  std::string name() const override { return "enright"; }

 private:
  double T_;
};

/// The 2D single vortex with period T (the shape returns at t = T).
class VortexField : public VelocityField<2> {
 public:
  explicit VortexField(double period = 8.0);
  VecD<2> velocity(const VecD<2>& x, double t) const override;
  MatD<2> jacobian(const VecD<2>& x, double t) const override;
  std::string name() const override { return "vortex"; }

 private:
  double T_;
};

/// A steady field sampled at points: `cloud` must carry velocities
/// (cloud.velocity); values and radii of the cloud are ignored except that a
/// per-point radius, when present, is each sample's kernel radius. Outside
/// every sample's support the velocity is zero (the field has no data there).
template <int D>
class SampledField : public VelocityField<D> {
 public:
  SampledField(PointCloud<D> cloud, float radius, const FitParams& fit = {});
  VecD<D> velocity(const VecD<D>& x, double t) const override;
  MatD<D> jacobian(const VecD<D>& x, double t) const override;
  std::string name() const override { return "sampled"; }
  size_t size() const { return cloud_.size(); }

 private:
  /// Dolbow blend of the component fits: value (and Jacobian if asked).
  void blend(const VecD<D>& x, VecD<D>* u, MatD<D>* J) const;

  PointCloud<D> cloud_;
  NeighborGrid<D> grid_;
  float radius_;
  std::vector<Quadratic<D>> fits_[D];
};

/// What a field is built from: a name and its parameters. Parameters that a
/// field does not use must stay at their defaults (checked), so a misspelt
/// scene parameter cannot pass silently.
struct VelocityFieldSpec {
  std::string name;             ///< rotation, enright (3D), vortex (2D), vdb, points (3D, from files)
  double period = 0.0;          ///< 0: the field's default (enright 3, vortex 8; rotation needs one)
  std::vector<double> center;   ///< rotation centre, D numbers (default: the origin)
  std::vector<double> axis;     ///< 3D rotation axis, 3 numbers (default +z)
  // Fields from files (vdb, points; pbls/io/velocity.h):
  std::string file;             ///< a .vdb file or '#' frame pattern (vdb), a PLY file (points)
  std::string grid;             ///< vdb: the grid's name; empty: the first float vector grid
  double fps = 0.0;             ///< vdb pattern: frames per second; 0: 24
  int first_frame = 0;          ///< vdb pattern: the frame at time 0
  double points_radius = 0.0;   ///< points: MLS kernel radius; 0: the file's kernel_radius comment
};

/// Makes the fields read from files (vdb, points). The evolution library
/// does not read files; pbls::io installs its reader
/// (install_velocity_readers(), pbls/io/velocity.h). Without one, asking for
/// such a field is an error saying so.
using VelocityFileReader = VelocityFieldPtr<3> (*)(const VelocityFieldSpec&);
void set_velocity_file_reader(VelocityFileReader reader);

/// How an analytic field is built in each dimension; null where the field
/// does not exist (enright is 3D only, vortex 2D only).
struct VelocityFieldMakers {
  VelocityFieldPtr<2> (*d2)(const VelocityFieldSpec&) = nullptr;
  VelocityFieldPtr<3> (*d3)(const VelocityFieldSpec&) = nullptr;
};

/// The analytic fields, one entry each (type_table.h): what
/// make_velocity_field accepts and the scene files' `field` parameter lists.
const TypeTable<VelocityFieldMakers>& velocity_field_types();

/// Builds an analytic field. Throws pbls::Error for an unknown name (listing
/// the valid ones for this dimension), a field of the wrong dimension, a
/// non-positive or non-finite period, or a malformed centre or axis.
template <int D>
VelocityFieldPtr<D> make_velocity_field(const VelocityFieldSpec& spec);

/// Names accepted by make_velocity_field for dimension D, comma separated,
/// in table order.
template <int D>
std::string velocity_field_names();

// ------------------------------------------------------------------------
// Time integration of point trajectories dx/dt = u(x, t).

enum class Integrator {
  Euler,   ///< forward Euler, first order (kept for comparisons and tests)
  SspRk3,  ///< Shu and Osher's three-stage strong-stability-preserving RK, third order
  Rk4,     ///< classical four-stage Runge-Kutta, fourth order
};

/// "euler", "ssp_rk3" (or "rk3"), "rk4"; pbls::Error names the valid ones.
Integrator parse_integrator(const std::string& name);
const char* to_string(Integrator i);
/// Formal order of accuracy (1, 3, 4).
int integrator_order(Integrator i);

/// Advances a trajectory point x from t to t + dt.
template <int D>
VecD<D> advance_point(const VelocityField<D>& field, Integrator scheme, const VecD<D>& x, double t, double dt);

/// Advances x together with a material normal n (dn/dt = -J^T n) by the same
/// scheme; n is renormalised at the end (the ODE is linear in n, so the
/// direction is what it integrates).
template <int D>
void advance_point_normal(const VelocityField<D>& field, Integrator scheme, VecD<D>& x, VecD<D>& n, double t,
                          double dt);

extern template class RotationField<2>;
extern template class RotationField<3>;
extern template class SampledField<2>;
extern template class SampledField<3>;

}  // namespace pbls
