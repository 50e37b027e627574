#pragma once
// Private to the coupling: vectors and boxes as its messages print them.
#include <flotsam/real.h>

#include <sstream>
#include <string>

namespace flotsam::coupling {

/// "[x, y, z]".
inline std::string vecText(const Vec3& v) {
  std::ostringstream s;
  s << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return s.str();
}

/// "[[x, y, z], [x, y, z]]": lo, then hi.
inline std::string boxText(const Aabb& box) {
  return "[" + vecText(box.lo) + ", " + vecText(box.hi) + "]";
}

}  // namespace flotsam::coupling
