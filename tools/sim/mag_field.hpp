// The magnetic field a walker meets indoors: the Earth field plus local dipoles (steel objects,
// wiring near walls) and, in a steel building, a smooth random field. Every part is a solution of
// the magnetostatic equations in free air (curl- and divergence-free), so the field is physically
// consistent in space, including its vertical gradient felt by the bounce.
#pragma once

#include <vector>

#include "base/types.hpp"
#include "tools/sim/rng.hpp"

namespace hips::sim {

class MagField {
 public:
  /// Earth field: |B| uT, dip (rad, positive down), magnetic north = world +y (declination 0).
  void set_earth(double b_ut, double dip_rad);
  /// A point dipole at `pos` with moment `m` in uT m^3 (B = (3 (m.r^) r^ - m) / r^3).
  void add_dipole(const Vec3& pos, const Vec3& m);
  /// A random dipole on a wall line from a to b (2-D), `behind` metres behind the wall face along
  /// -normal_in, strength uniform in [k_lo, k_hi] uT m^3, random direction. Returns nothing.
  void add_wall_dipoles(const Vec2& a, const Vec2& b, const Vec2& normal_in, double per_metre,
                        double k_lo, double k_hi, Rng& rng);
  /// A smooth random field: `modes` harmonic modes (wavelengths lambda_lo..lambda_hi m) with a
  /// horizontal per-axis RMS of about rms_ut, plus a constant offset. Amplitudes refer to z_ref.
  void add_smooth_field(int modes, double lambda_lo, double lambda_hi, double rms_ut,
                        const Vec3& offset_ut, double z_ref, Rng& rng);

  Vec3 earth() const { return earth_; }
  /// Field at `p` (world, uT): Earth + disturbances.
  Vec3 at(const Vec3& p) const;
  /// Disturbance only.
  Vec3 disturbance(const Vec3& p) const;

 private:
  struct Dipole {
    Vec3 pos;
    Vec3 m;
  };
  struct Mode {
    double kx, ky, k, phase, amp, z_ref;
  };
  Vec3 earth_ = Vec3(0.0, 24.0, -41.6);
  Vec3 offset_ = Vec3::Zero();
  std::vector<Dipole> dipoles_;
  std::vector<Mode> modes_;
};

}  // namespace hips::sim
