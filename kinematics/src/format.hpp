// Private to aerom_kinematics: numbers in error messages, 6 significant digits.
#pragma once

#include <sstream>
#include <string>

namespace aerom::detail {

inline std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace aerom::detail
