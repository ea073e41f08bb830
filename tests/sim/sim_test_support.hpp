// The simulator's tests' shared pieces: the straight 30 m walk's options, a file hash for the
// byte-for-byte checks, and a strapdown of IMU samples for checking the kinematics (the simulated
// chips' convention: each sample the average over its period, centred at its time; attitude from
// the gyro, gravity removed from the rotated specific force).
#pragma once

#include <cstdint>
#include <string>

#include "firmware/estimation/rotation.hpp"
#include "tools/sim/scenarios.hpp"
#include "tools/sim/sim.hpp"

namespace hips::sim {

inline ScenarioOptions straight(uint64_t seed, double speed) {
  ScenarioOptions o;
  o.scenario = Scenario::kStraight30m;
  o.seed = seed;
  o.speed_mps = speed;
  return o;
}

/// FNV-1a of a file's bytes (the byte-for-byte checks' hashes).
inline uint64_t fnv1a(const std::string& s) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : s) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  return h;
}

struct Strapdown {
  Quat q;
  Vec3 v = Vec3::Zero(), p;
  void step(const ImuSample& s, double T) {
    const Quat q_mid = q * estimation::quat_exp(s.gyr * (0.5 * T));
    const Vec3 a = q_mid * s.acc - Vec3(0.0, 0.0, kGravity);
    p += v * T + 0.5 * a * T * T;
    v += a * T;
    q = q * estimation::quat_exp(s.gyr * T);
  }
};

}  // namespace hips::sim
