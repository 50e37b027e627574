// Loads on boundary sets: the fluid's force and torque on each rigid body,
// the exact reaction to the wall terms (Akinci et al. 2012, eq. 10 for the
// pressure and sec. 4.2 for the friction) the fluid felt in the step.
#include "boundary_loads.h"

#include "../world_state.h"

#include <vector>

namespace flotsam {

void computeBoundaryLoads(WorldState& s, Real mass) {
  if (!s.anyLoadReported) return;
  std::vector<Eigen::Vector3d> force(s.sets.size(), Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> torque(s.sets.size(), Eigen::Vector3d::Zero());
  std::vector<std::size_t> contacts(s.sets.size(), 0), particles(s.sets.size(), 0);
  // The last particle counted for each set: a particle's pairs with one set
  // are not always adjacent in its list.
  std::vector<std::size_t> lastParticle(s.sets.size(), ~std::size_t(0));
  const double m = mass;
  const std::size_t n = s.x.size();
  FLOTSAM_ASSERT(s.boundaryPairAccel.size() == s.boundaryNbrs.indices.size(),
                 "loads are reported but the step recorded no per-pair accelerations");
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t begin = s.boundaryNbrs.begin[i], end = s.boundaryNbrs.end[i];
    for (std::uint32_t k = begin; k < end; ++k) {
      const std::uint32_t b = s.boundaryNbrs.indices[k];
      const std::uint32_t slot = s.bset[b];
      if (!s.sets[slot].reportLoad) continue;
      // The sample feels exactly minus what it does to the fluid particle.
      const Eigen::Vector3d f = -m * s.boundaryPairAccel[k].cast<double>();
      const Eigen::Vector3d arm = (s.bx[b] - s.sets[slot].state.translation).cast<double>();
      force[slot] += f;
      torque[slot] += arm.cross(f);
      ++contacts[slot];
      if (lastParticle[slot] != i) {
        lastParticle[slot] = i;
        ++particles[slot];
      }
    }
  }
  for (std::size_t slot = 0; slot < s.sets.size(); ++slot) {
    s.sets[slot].load.force = force[slot].cast<Real>();
    s.sets[slot].load.torque = torque[slot].cast<Real>();
    s.sets[slot].load.contacts = contacts[slot];
    s.sets[slot].load.particles = particles[slot];
  }
}

}  // namespace flotsam
