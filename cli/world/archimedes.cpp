#include <flotsam/cli/archimedes.h>

namespace flotsam::cli {

double submergedFraction(const BodySettings& body, const Vec3& centre, const Quat& rotation,
                         double level) {
  if (body.shape.type != ShapeType::Box) return 0;
  constexpr int kGrid = 24;
  const Vec3 e = body.shape.halfExtents.cast<Real>();
  int below = 0;
  for (int i = 0; i < kGrid; ++i)
    for (int j = 0; j < kGrid; ++j)
      for (int k = 0; k < kGrid; ++k) {
        const Vec3 unit((Real(i) + Real(0.5)) / kGrid, (Real(j) + Real(0.5)) / kGrid,
                        (Real(k) + Real(0.5)) / kGrid);
        const Vec3 local = e.cwiseProduct(2 * unit - Vec3::Ones());
        if ((rotation * local + centre).y() < level) ++below;
      }
  return double(below) / (kGrid * kGrid * kGrid);
}

double waterLevel(const Scene& scene, std::size_t fluidParticles, std::span<const BodyPose> poses) {
  if (!scene.container) return 0;
  const double r = scene.simulation.particleRadius;
  const auto& box = *scene.container;
  const double area = (box.max.x() - box.min.x()) * (box.max.z() - box.min.z());
  const double fluidVolume = double(fluidParticles) * 8 * r * r * r;
  // A·(L − floor) − Σ V_b f_b(L) − V_fluid rises with L: bisection.
  double lo = box.min.y(), hi = box.max.y() + 1;
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    double displaced = 0;
    for (std::size_t i = 0; i < scene.bodies.size() && i < poses.size(); ++i)
      displaced += 8 * scene.bodies[i].shape.halfExtents.prod() *
                   submergedFraction(scene.bodies[i], poses[i].position, poses[i].rotation, mid);
    (area * (mid - box.min.y()) - displaced - fluidVolume > 0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace flotsam::cli
