// aerom/kinematics/units.hpp: the unit conversions, defined once for every layer.
//
// aerom computes in SI units and radians; degrees appear only where a name says so (`_deg`,
// `_deg_s`, `_deg_s2`: case files, reports, figures), as the paper gives its inputs. Convert at
// that boundary, with these and nothing else:
//   angle_rad = angle_deg * kRadPerDeg,   angle_deg = angle_rad * kDegPerRad.
#pragma once

#include <cmath>

namespace aerom {

inline constexpr double kRadPerDeg = M_PI / 180.0;
inline constexpr double kDegPerRad = 180.0 / M_PI;

}  // namespace aerom
