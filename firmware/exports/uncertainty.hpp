// One number for a 2x2 position covariance, the way the outputs report it.
//
// The CoT schema defines point/@ce as "the one sigma point for a zero mean normal (Gaussian)
// distribution" of a circular error. For a circular distribution (P = s^2 I) that is s, and a
// circle of radius s holds 1 - exp(-1/2) = 39.35 % of the probability. For an elliptical P we
// report the radius of the circle about the estimate that holds that same 39.35 %: it equals
// s for circular P, lies between the minor and major 1-sigma semi-axes, and does not depend on
// the frame (rotation-invariant). sqrt(trace) (DRMS) or the major axis would over-state a
// circular 1-sigma by up to 41 %; the schema's wording asks for this.
#pragma once

#include "firmware/estimation/types.hpp"

namespace hips::exports {

/// The circular 1-sigma error (m) of P as described above. NaN when P has a non-finite entry,
/// infinity when its eigenvalues overflow (entries near 1e308); 0 for a zero covariance.
double circular_sigma(const Mat2& cov);

/// The 1-sigma ellipse of P: semi-axes (m) and the major axis direction (rad, CCW from +x).
struct SigmaEllipse {
  double major = 0.0;
  double minor = 0.0;
  double angle_rad = 0.0;
};
SigmaEllipse sigma_ellipse(const Mat2& cov);

}  // namespace hips::exports
