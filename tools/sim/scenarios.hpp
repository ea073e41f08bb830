// The scenarios: building geometry, route, checkpoints, tag deployment and magnetic field, all
// drawn from the RISING design.
#pragma once

#include <string>
#include <vector>

#include "tools/sim/mag_field.hpp"
#include "tools/sim/sim.hpp"
#include "tools/sim/walk.hpp"

namespace hips::sim {

struct ScenarioSetup {
  WalkPlan plan;
  std::vector<TagSite> tags;  ///< deployed tags (after the TagSet choice)
  MagField field;
  std::string description;  ///< one line, for the recording's metadata
};

/// Builds the scenario of `opt` (without the walker or sensor errors). False with *err.
bool build_scenario(const ScenarioOptions& opt, ScenarioSetup* out, std::string* err);

/// Stream numbers of the seed's independent random sequences.
enum RngStream : uint64_t {
  kStreamGeometry = 1,
  kStreamWalker = 2,
  kStreamErrors = 3,
  kStreamImuNoise = 4,
  kStreamMagNoise = 5,
  kStreamTags = 6,
  kStreamImuTiming = 7,
  kStreamMagTiming = 8,
  kStreamField = 9,
  kStreamSteps = 10,
  kStreamStops = 11,
  kStreamChores = 12,
  kStreamGait = 13,
};

}  // namespace hips::sim
