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
  // One stream, not "[" + std::string&&: GCC 12 at -O3 reports a false
  // -Wrestrict overlap inside the inlined std::string::insert.
  std::ostringstream s;
  s << "[" << vecText(box.lo) << ", " << vecText(box.hi) << "]";
  return s.str();
}

}  // namespace flotsam::coupling
