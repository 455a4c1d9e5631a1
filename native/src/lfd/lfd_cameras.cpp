// The original program's camera sets and rotation table, compiled in from lfd_tables.inc.
#include <string>

#include "autodt/core/error.h"
#include "autodt/lfd/lfd.h"

namespace autodt {
namespace {
#include "lfd_tables.inc"
}  // namespace

Eigen::Vector3d lfd_camera(int light_field, int camera) {
  if (light_field < 0 || light_field >= kLfdLightFields || camera < 0 || camera >= kLfdCameras)
    throw UsageError("lfd_camera: no camera " + std::to_string(camera) + " in light field " +
                     std::to_string(light_field));
  const double* c = kLightFieldCameras[light_field][camera];
  return Eigen::Vector3d(c[0], c[1], c[2]);
}

const std::array<std::array<int, kLfdCameras>, kLfdRotations>& lfd_rotations() {
  static const auto table = [] {
    std::array<std::array<int, kLfdCameras>, kLfdRotations> t{};
    for (int r = 0; r < kLfdRotations; ++r)
      for (int c = 0; c < kLfdCameras; ++c) t[r][c] = kDodecahedronRotations[r][c];
    return t;
  }();
  return table;
}

}  // namespace autodt
