// Offscreen rendering of triangle meshes: silhouettes for the light field descriptor and shaded
// images for contact sheets. The interface hides the backends (native/src/render/): a CPU
// silhouette rasteriser that needs no GL (silhouette_rasterizer.cpp) and OSMesa (software GL,
// osmesa_renderer.cpp). make_renderer() takes silhouettes from the first and shading from the
// second; make_osmesa_renderer() does everything through OSMesa, the reference the rasteriser is
// tested against.
//
// Conventions shared by every method: orthographic projection; the camera's right axis is
// normalize(up x back) with back = normalize(eye - target), so +x is right and +up is up in the
// image; the depth range always encloses the whole mesh (nothing is clipped by near/far planes,
// whatever the eye's distance). Images are rows top to bottom.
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

// V  #V by 3 vertex positions; F  #F by 3 vertex indices (any orientation: both sides are drawn).
// Precondition: indices in [0, #V); throws autodt::Error otherwise, and for size < 1.
class Renderer {
public:
  virtual ~Renderer() = default;
  // 1-channel size x size coverage image: 255 where any triangle covers the pixel centre (what
  // the original LFD program reads from its depth buffer as "nearer than the far plane"), 0
  // elsewhere; a centre exactly on an edge counts as GL counts it (left and bottom edges), and a
  // face with a non-finite vertex covers nothing. The view shows [-half_extent, half_extent]^2.
  virtual Image silhouette(const MatrixX3d& V, const MatrixX3i& F, const OrthoCamera& camera, int size) = 0;
  // silhouette() for several cameras, preparing the mesh once (the LFD's 100 views). Both backends
  // draw only the faces that can change a pixel (on a closed mesh, the front faces): the images are
  // those of drawing every face, several times faster on dense meshes. The two backends give the
  // same pixels (GL's rule: 8 sub-pixel bits, bottom-left fill convention in top-down rows),
  // except along the edges of faces that cross the border of the view, which GL clips (a few
  // pixels per million; see silhouette_rasterizer.cpp).
  virtual std::vector<Image> silhouettes(const MatrixX3d& V, const MatrixX3i& F,
                                         const std::vector<OrthoCamera>& cameras, int size) = 0;
  // 3-channel width x height image: Lambert shading by a key light from the upper left of the
  // camera plus a weaker fill light, both sides of every face lit alike, 2 x 2 supersampled. The
  // vertical extent is [-half_extent, half_extent]; the horizontal one scales with width / height.
  // Flat: one normal per face; Smooth: area-weighted vertex normals.
  virtual Image shaded(const MatrixX3d& V, const MatrixX3i& F, const OrthoCamera& camera, int width,
                       int height, const ShadedStyle& style) = 0;
};

// The default renderer: silhouettes from the CPU rasteriser, which uses no GL at all (so it works
// inside a process whose GL is another library's, such as Blender), and shaded() through OSMesa,
// whose context is created by the first shaded() call (which throws autodt::Error when none can be
// created). Sizes up to 16384. One renderer per thread: its methods must be called from one thread
// at a time.
std::unique_ptr<Renderer> make_renderer();

// Every method through OSMesa (llvmpipe, software GL): the reference for the silhouettes, and
// what shaded() uses. One per thread (each owns its GL context). Throws autodt::Error when no
// context can be created.
std::unique_ptr<Renderer> make_osmesa_renderer();

// Writes an image as PNG (8-bit gray or RGB, zlib-compressed) through a temporary sibling and a
// rename, so a failure leaves no partial file. Throws autodt::Error naming the file on an I/O
// failure, and for an image whose pixel count does not match its size.
void write_png(const std::filesystem::path& path, const Image& image);

}  // namespace autodt
