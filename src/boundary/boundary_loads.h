#pragma once
// Private to the fluid core: the fluid's force and torque on each boundary
// set, from the per-pair accelerations the step recorded.

#include <flotsam/real.h>

namespace flotsam {

struct WorldState;

/// The force→torque transfer onto each set that reports its load: every
/// fluid–sample pair's force −m a_ib (a_ib the acceleration sample b gave
/// fluid particle i, s.boundaryPairAccel; Newton's third law), summed per
/// set with its torque (x_b − c) × f about the set's frame origin c, into
/// BoundarySlot::load. `mass` is a fluid particle's, kg. Serial and in list
/// order: the load is the same bit for bit whatever the thread count.
void computeBoundaryLoads(WorldState& s, Real mass);

}  // namespace flotsam
