#include "tools/sim/mag_field.hpp"

#include <algorithm>
#include <cmath>

namespace hips::sim {

void MagField::set_earth(double b_ut, double dip_rad) {
  earth_ = Vec3(0.0, b_ut * std::cos(dip_rad), -b_ut * std::sin(dip_rad));
}

void MagField::add_dipole(const Vec3& pos, const Vec3& m) { dipoles_.push_back({pos, m}); }

void MagField::add_wall_dipoles(const Vec2& a, const Vec2& b, const Vec2& normal_in,
                                double per_metre, double k_lo, double k_hi, Rng& rng) {
  const Vec2 ab = b - a;
  const double len = ab.norm();
  if (!(len > 0.0) || !(per_metre > 0.0)) return;
  // Spacing uniform in [0.5, 1.5] / density: "a few per 10 m", never bunched on top of each other.
  double s = rng.uniform(0.0, 1.0 / per_metre);
  while (s < len) {
    const Vec2 on = a + ab * (s / len);
    const double behind = rng.uniform(0.1, 0.5);
    const Vec2 q = on - normal_in * behind;
    const double z = rng.uniform(0.2, 2.2);
    // Random direction, uniform on the sphere.
    const double cz = rng.uniform(-1.0, 1.0);
    const double az = rng.uniform(0.0, 2.0 * kPi);
    const double sz = std::sqrt(std::max(0.0, 1.0 - cz * cz));
    const Vec3 dir(sz * std::cos(az), sz * std::sin(az), cz);
    add_dipole(Vec3(q.x(), q.y(), z), rng.uniform(k_lo, k_hi) * dir);
    s += rng.uniform(0.5, 1.5) / per_metre;
  }
}

void MagField::add_smooth_field(int modes, double lambda_lo, double lambda_hi, double rms_ut,
                                const Vec3& offset_ut, double z_ref, Rng& rng) {
  offset_ += offset_ut;
  if (modes <= 0) return;
  // Each mode is B = -grad Phi of the harmonic potential Phi = c exp(k z) cos(k.x + phase) (a field
  // made by sources below/around the floor), so it is curl- and divergence-free. Per mode the
  // horizontal components have mean square amp^2/4 each, so amp = 2 rms / sqrt(modes) in the mean.
  const double base_amp = 2.0 * rms_ut / std::sqrt(static_cast<double>(modes));
  for (int i = 0; i < modes; ++i) {
    const double lambda = rng.uniform(lambda_lo, lambda_hi);
    const double k = 2.0 * kPi / lambda;
    const double dir = rng.uniform(0.0, 2.0 * kPi);
    Mode m;
    m.kx = k * std::cos(dir);
    m.ky = k * std::sin(dir);
    m.k = k;
    m.phase = rng.uniform(0.0, 2.0 * kPi);
    m.amp = base_amp * rng.uniform(0.5, 1.5);
    m.z_ref = z_ref;
    modes_.push_back(m);
  }
}

Vec3 MagField::disturbance(const Vec3& p) const {
  Vec3 b = offset_;
  for (const auto& d : dipoles_) {
    Vec3 r = p - d.pos;
    double rn = r.norm();
    if (rn < 0.3) {  // never inside the object: clamp the distance (the walker stays in the aisle)
      r = (rn > 1e-9 ? Vec3(r / rn) : Vec3(Vec3::UnitZ())) * 0.3;
      rn = 0.3;
    }
    const Vec3 rh = r / rn;
    b += (3.0 * d.m.dot(rh) * rh - d.m) / (rn * rn * rn);
  }
  for (const auto& m : modes_) {
    const double th = m.kx * p.x() + m.ky * p.y() + m.phase;
    const double e = m.amp * std::exp(m.k * (p.z() - m.z_ref));
    const double s = std::sin(th), c = std::cos(th);
    // -grad of (amp/k) e^{k z} cos(th): (kx/k sin, ky/k sin, -cos) * amp e^{k (z - z_ref)}
    b += e * Vec3(m.kx / m.k * s, m.ky / m.k * s, -c);
  }
  return b;
}

Vec3 MagField::at(const Vec3& p) const { return earth_ + disturbance(p); }

}  // namespace hips::sim
