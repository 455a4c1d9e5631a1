// Offscreen rendering of triangle meshes: silhouettes for the light field descriptor and shaded
// images for contact sheets. The interface hides the backend (OSMesa, see osmesa_renderer.h).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "autodt/mesh/mesh.h"

namespace autodt {

// 8-bit image, rows top to bottom, `channels` interleaved bytes per pixel (1 gray, 3 RGB).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<std::uint8_t> pixels;
  std::uint8_t* at(int x, int y) { return &pixels[(static_cast<std::size_t>(y) * width + x) * channels]; }
  const std::uint8_t* at(int x, int y) const { return &pixels[(static_cast<std::size_t>(y) * width + x) * channels]; }
};

// An orthographic camera looking from `eye` towards `target`; the view shows [-half_extent,
// half_extent]^2 around the target in camera coordinates.
struct OrthoCamera {
  Eigen::Vector3d eye{0, 0, 1};
  Eigen::Vector3d target{0, 0, 0};
  Eigen::Vector3d up{0, 1, 0};  // replaced by another axis when parallel to the view direction
  double half_extent = 1.0;
};

enum class Shading { Flat, Smooth };

struct ShadedStyle {
  Shading shading = Shading::Smooth;
  Eigen::Vector3f color{0.70f, 0.72f, 0.78f};
  Eigen::Vector3f background{1.0f, 1.0f, 1.0f};
};

class Renderer {
public:
  virtual ~Renderer() = default;
  // 1-channel coverage image: 255 where any triangle covers the pixel, 0 elsewhere.
  virtual Image silhouette(const MatrixX3d& V, const MatrixX3i& F, const OrthoCamera& camera, int size) = 0;
  // 3-channel lit image.
  virtual Image shaded(const MatrixX3d& V, const MatrixX3i& F, const OrthoCamera& camera, int width,
                       int height, const ShadedStyle& style) = 0;
};

// The default backend (OSMesa). One renderer per thread: each owns its GL context.
// Throws autodt::Error when no context can be created.
std::unique_ptr<Renderer> make_renderer();

// Writes an image as PNG (atomically). Throws autodt::Error on an I/O failure.
void write_png(const std::filesystem::path& path, const Image& image);

}  // namespace autodt
