// The OSMesa backend of autodt::Renderer: a legacy (compatibility profile) GL context rendering into
// client memory, meshes drawn from vertex arrays (immediate mode costs the original LFD program
// most of its time). OSMesa has no back buffer: glFinish() before reading pixels.
#include <GL/osmesa.h>
#include <GL/gl.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

#include "autodt/core/error.h"
#include "autodt/render/renderer.h"
#include "render_common.h"

namespace autodt {
namespace {

using render_detail::check_mesh;
using render_detail::view_basis;
using render_detail::ViewBasis;

// Column-major 4x4 matrices, as glLoadMatrixd wants them.
using Mat4 = std::array<double, 16>;

// World -> eye coordinates (eye at the origin, looking down -z).
Mat4 look_at(const OrthoCamera& camera, const ViewBasis& b) {
  Mat4 m{};
  for (int c = 0; c < 3; ++c) {
    m[c * 4 + 0] = b.right(c);
    m[c * 4 + 1] = b.up(c);
    m[c * 4 + 2] = b.back(c);
  }
  m[12] = -b.right.dot(camera.eye);
  m[13] = -b.up.dot(camera.eye);
  m[14] = -b.back.dot(camera.eye);
  m[15] = 1;
  return m;
}

Mat4 ortho(double l, double r, double bottom, double top, double n, double f) {
  Mat4 m{};
  m[0] = 2 / (r - l);
  m[5] = 2 / (top - bottom);
  m[10] = -2 / (f - n);
  m[12] = -(r + l) / (r - l);
  m[13] = -(top + bottom) / (top - bottom);
  m[14] = -(f + n) / (f - n);
  m[15] = 1;
  return m;
}

// Near and far distances along the view direction that enclose every vertex, with a margin so
// that faces on the bounding planes are kept.
std::pair<double, double> depth_range(const std::vector<float>& xyz, const OrthoCamera& camera,
                                      const ViewBasis& b) {
  double lo = 0, hi = 0;
  bool any = false;
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const Eigen::Vector3d p(xyz[i], xyz[i + 1], xyz[i + 2]);
    const double d = -b.back.dot(p - camera.eye);  // distance in front of the eye
    if (!any || d < lo) lo = d;
    if (!any || d > hi) hi = d;
    any = true;
  }
  const double margin = 1e-3 * std::max(1.0, hi - lo) + 1e-6;
  return {lo - margin, hi + margin};
}

class OsMesaRenderer final : public Renderer {
public:
  OsMesaRenderer() {
    // llvmpipe's own rasteriser threads would compete with ours: we parallelise over meshes, one
    // renderer per thread. A user's explicit setting wins.
    static std::once_flag env_once;
    std::call_once(env_once, [] { ::setenv("LP_NUM_THREADS", "0", 0); });
    context_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    if (!context_) throw Error("renderer: cannot create an OSMesa context (is libosmesa6 installed?)");
  }
  ~OsMesaRenderer() override {
    if (context_) OSMesaDestroyContext(context_);
  }

  Image silhouette(const MatrixX3d& V, const MatrixX3i& F, const OrthoCamera& camera, int size) override {
    return silhouettes(V, F, {camera}, size).front();
  }

  // Each view sends only the triangles that can change a pixel (llvmpipe's cost is per triangle;
  // see select_faces). Coverage is written as colour, without a depth test, straight into our own
  // buffer (nothing to read back).
  std::vector<Image> silhouettes(const MatrixX3d& V, const MatrixX3i& F, const std::vector<OrthoCamera>& cameras,
                                 int size) override {
    check_mesh(V, F);
    if (size < 1) throw Error("renderer: image size must be positive");
    std::vector<ViewBasis> bases;
    for (const OrthoCamera& camera : cameras) bases.push_back(view_basis(camera));
    upload(V, F);
    boundary_ = render_detail::surface_boundary(index_);
    make_current(size, size);
    glDisable(GL_LIGHTING);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_DITHER);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glClearColor(0, 0, 0, 0);
    glColor4f(1, 1, 1, 1);
    glEnableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, xyz_.data());
    std::vector<Image> images;
    images.reserve(cameras.size());
    for (std::size_t k = 0; k < cameras.size(); ++k) {
      const OrthoCamera& camera = cameras[k];
      load_matrices(camera, bases[k], camera.half_extent, camera.half_extent);
      select_faces(camera, bases[k], size);
      glClear(GL_COLOR_BUFFER_BIT);
      if (!visible_.empty())
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(visible_.size()), GL_UNSIGNED_INT, visible_.data());
      glFinish();
      Image image;
      image.width = image.height = size;
      image.channels = 1;
      image.pixels.resize(static_cast<std::size_t>(size) * size);
      for (int y = 0; y < size; ++y) {  // the buffer's rows run bottom to top
        const std::uint8_t* src = &color_[static_cast<std::size_t>(size - 1 - y) * size * 4];
        std::uint8_t* dst = image.at(0, y);
        for (int x = 0; x < size; ++x) {
          std::uint32_t rgba;
          std::memcpy(&rgba, src + 4 * x, 4);
          dst[x] = rgba ? 255 : 0;
        }
      }
      images.push_back(std::move(image));
    }
    return images;
  }

  Image shaded(const MatrixX3d& V, const MatrixX3i& F, const OrthoCamera& camera, int width, int height,
               const ShadedStyle& style) override {
    check_mesh(V, F);
    if (width < 1 || height < 1) throw Error("renderer: image size must be positive");
    constexpr int ss = 2;  // supersampling factor per axis
    const int W = width * ss, H = height * ss;
    make_current(W, H);
    const ViewBasis b = view_basis(camera);
    upload_shaded(V, F, style.shading);

    glClearColor(style.background.x(), style.background.y(), style.background.z(), 1.0f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glDisable(GL_CULL_FACE);
    glEnable(GL_NORMALIZE);
    glShadeModel(GL_SMOOTH);

    // Lights are given in eye coordinates (identity modelview), so they follow the camera.
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glEnable(GL_LIGHTING);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
    const GLfloat ambient[4] = {0.18f, 0.18f, 0.20f, 1.0f};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, ambient);
    const GLfloat key_dir[4] = {-0.45f, 0.55f, 0.70f, 0.0f};
    const GLfloat key_color[4] = {0.80f, 0.80f, 0.78f, 1.0f};
    const GLfloat fill_dir[4] = {0.60f, -0.25f, 0.76f, 0.0f};
    const GLfloat fill_color[4] = {0.28f, 0.29f, 0.32f, 1.0f};
    const GLfloat black[4] = {0, 0, 0, 1};
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, key_dir);
    glLightfv(GL_LIGHT0, GL_DIFFUSE, key_color);
    glLightfv(GL_LIGHT0, GL_SPECULAR, black);
    glLightfv(GL_LIGHT0, GL_AMBIENT, black);
    glEnable(GL_LIGHT1);
    glLightfv(GL_LIGHT1, GL_POSITION, fill_dir);
    glLightfv(GL_LIGHT1, GL_DIFFUSE, fill_color);
    glLightfv(GL_LIGHT1, GL_SPECULAR, black);
    glLightfv(GL_LIGHT1, GL_AMBIENT, black);
    const GLfloat color[4] = {style.color.x(), style.color.y(), style.color.z(), 1.0f};
    glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE, color);
    glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, black);

    const double half_h = camera.half_extent;
    const double half_w = camera.half_extent * static_cast<double>(width) / height;
    load_matrices(camera, b, half_w, half_h);

    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, xyz_.data());
    glNormalPointer(GL_FLOAT, 0, normals_.data());
    if (!index_.empty()) glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(index_.size()), GL_UNSIGNED_INT, index_.data());
    glFinish();
    glDisableClientState(GL_NORMAL_ARRAY);
    glDisable(GL_LIGHTING);

    // Box-filter the supersampled colour buffer (RGBA, bottom row first) down to the image.
    Image image;
    image.width = width;
    image.height = height;
    image.channels = 3;
    image.pixels.resize(static_cast<std::size_t>(width) * height * 3);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        for (int c = 0; c < 3; ++c) {
          int sum = 0;
          for (int dy = 0; dy < ss; ++dy)
            for (int dx = 0; dx < ss; ++dx) {
              const int gy = H - 1 - (y * ss + dy);
              sum += color_[(static_cast<std::size_t>(gy) * W + x * ss + dx) * 4 + c];
            }
          image.at(x, y)[c] = static_cast<std::uint8_t>((sum + ss * ss / 2) / (ss * ss));
        }
    return image;
  }

private:
  void make_current(int w, int h) {
    if (w != width_ || h != height_) {
      color_.assign(static_cast<std::size_t>(w) * h * 4, 0);
      width_ = w;
      height_ = h;
    }
    if (!OSMesaMakeCurrent(context_, color_.data(), GL_UNSIGNED_BYTE, w, h))
      throw Error("renderer: cannot bind the OSMesa context to a " + std::to_string(w) + " x " +
                  std::to_string(h) + " buffer");
    glViewport(0, 0, w, h);
  }

  void load_matrices(const OrthoCamera& camera, const ViewBasis& b, double half_w, double half_h) {
    const auto [n, f] = depth_range(xyz_, camera, b);
    const Mat4 p = ortho(-half_w, half_w, -half_h, half_h, n, f);
    const Mat4 mv = look_at(camera, b);
    glMatrixMode(GL_PROJECTION);
    glLoadMatrixd(p.data());
    glMatrixMode(GL_MODELVIEW);
    glLoadMatrixd(mv.data());
  }

  // window_ = the window coordinates (x right, y up, in pixels) of the mesh's vertices.
  void project(const OrthoCamera& camera, const ViewBasis& b, int size) {
    const float half = static_cast<float>(0.5 * size / camera.half_extent);
    const float centre = 0.5f * static_cast<float>(size);
    const Eigen::Vector3f right = b.right.cast<float>(), up = b.up.cast<float>();
    const float ox = right.dot(camera.eye.cast<float>()), oy = up.dot(camera.eye.cast<float>());
    const std::size_t nv = xyz_.size() / 3;
    window_.resize(nv * 2);
    for (std::size_t i = 0; i < nv; ++i) {
      const float* p = &xyz_[3 * i];
      window_[2 * i] = (right.x() * p[0] + right.y() * p[1] + right.z() * p[2] - ox) * half + centre;
      window_[2 * i + 1] = (up.x() * p[0] + up.y() * p[1] + up.z() * p[2] - oy) * half + centre;
    }
  }

  // visible_ = the triangles of index_ that can change a pixel of this view:
  // - their window bounding box contains a pixel centre (widened by a margin well above
  //   llvmpipe's 1/256-pixel vertex snapping, so no triangle that GL would draw is dropped);
  // - and, on an oriented surface, they face the camera (counter-clockwise in window
  //   coordinates, as GL's front faces, allowing for GL's snapping of the vertices), or they lie
  //   within the box of a projected boundary loop.
  //   Over any point, (front faces) - (back faces) covering it is the winding number of the
  //   projected boundary around it; outside every loop's box that is 0, so a back face there
  //   always has a front face over it. A closed mesh thus loses all its back faces, a horse with one
  //   small hole nearly all, and the pixels stay exactly those of drawing every face.
  void select_faces(const OrthoCamera& camera, const ViewBasis& b, int size) {
    project(camera, b, size);
    const bool cull = boundary_.oriented;
    constexpr float margin = 1.0f / 32;
    // The loops' window boxes; many loops are merged into one box (still a superset).
    boxes_.clear();
    for (const auto& loop : boundary_.loops) {
      std::array<float, 4> box{window_[2 * loop[0]], window_[2 * loop[0]], window_[2 * loop[0] + 1],
                               window_[2 * loop[0] + 1]};
      for (const GLuint v : loop) {
        box[0] = std::min(box[0], window_[2 * v]);
        box[1] = std::max(box[1], window_[2 * v]);
        box[2] = std::min(box[2], window_[2 * v + 1]);
        box[3] = std::max(box[3], window_[2 * v + 1]);
      }
      boxes_.push_back({box[0] - margin, box[1] + margin, box[2] - margin, box[3] + margin});
    }
    if (boxes_.size() > 8) {
      std::array<float, 4> all = boxes_[0];
      for (const auto& q : boxes_) all = {std::min(all[0], q[0]), std::max(all[1], q[1]), std::min(all[2], q[2]), std::max(all[3], q[3])};
      boxes_.assign(1, all);
    }
    const float limit = static_cast<float>(size);
    // floor(v) for v > -1 without a libm call.
    auto floor_above_minus_one = [](float v) { return static_cast<float>(static_cast<int>(v + 1.0f)) - 1.0f; };
    visible_.resize(index_.size() + 3);
    std::size_t kept = 0;
    // Branch-free: every triangle is written, and kept only when it passes (the tests are
    // unpredictable, mispredicted branches cost more than the stores).
    for (std::size_t f = 0; f + 2 < index_.size(); f += 3) {
      const float* a = &window_[2 * index_[f]];
      const float* c = &window_[2 * index_[f + 1]];
      const float* d = &window_[2 * index_[f + 2]];
      const float lo_x = std::min(a[0], std::min(c[0], d[0])), hi_x = std::max(a[0], std::max(c[0], d[0]));
      const float lo_y = std::min(a[1], std::min(c[1], d[1])), hi_y = std::max(a[1], std::max(c[1], d[1]));
      // GL decides the orientation on the snapped vertices: each moves by up to 1/512 pixel per
      // axis, which changes the doubled area by up to (sum of the edges' L1 lengths) / 512. A face
      // whose sign could flip counts as a front face (a long sliver can cover pixel centres).
      const float area2 = (c[0] - a[0]) * (d[1] - a[1]) - (c[1] - a[1]) * (d[0] - a[0]);
      const float perimeter1 = std::abs(c[0] - a[0]) + std::abs(c[1] - a[1]) + std::abs(d[0] - c[0]) +
                               std::abs(d[1] - c[1]) + std::abs(a[0] - d[0]) + std::abs(a[1] - d[1]);
      bool keep = !cull || area2 >= -(perimeter1 * (1.0f / 256) + 1e-4f);
      for (const auto& q : boxes_) keep |= (lo_x <= q[1]) & (hi_x >= q[0]) & (lo_y <= q[3]) & (hi_y >= q[2]);
      const float x0 = std::max(0.0f, lo_x - margin), x1 = std::min(limit, hi_x + margin);
      const float y0 = std::max(0.0f, lo_y - margin), y1 = std::min(limit, hi_y + margin);
      // Some pixel centre i + 0.5 in [x0, x1] and some j + 0.5 in [y0, y1] (then the box is also
      // inside the image): the largest integer below x1 - 0.5 is not below x0 - 0.5, likewise y.
      const bool centre = (floor_above_minus_one(x1 - 0.5f) >= x0 - 0.5f) & (floor_above_minus_one(y1 - 0.5f) >= y0 - 0.5f);
      visible_[kept] = index_[f];
      visible_[kept + 1] = index_[f + 1];
      visible_[kept + 2] = index_[f + 2];
      kept += 3 * static_cast<std::size_t>(keep & centre);
    }
    visible_.resize(kept);
  }

  void upload(const MatrixX3d& V, const MatrixX3i& F) {
    xyz_.resize(static_cast<std::size_t>(V.rows()) * 3);
    for (Eigen::Index i = 0; i < V.rows(); ++i)
      for (int c = 0; c < 3; ++c) xyz_[static_cast<std::size_t>(i) * 3 + c] = static_cast<float>(V(i, c));
    index_.resize(static_cast<std::size_t>(F.rows()) * 3);
    for (Eigen::Index i = 0; i < F.rows(); ++i)
      for (int c = 0; c < 3; ++c) index_[static_cast<std::size_t>(i) * 3 + c] = static_cast<GLuint>(F(i, c));
  }

  void upload_shaded(const MatrixX3d& V, const MatrixX3i& F, Shading shading) {
    if (shading == Shading::Smooth) {
      upload(V, F);
      std::vector<Eigen::Vector3d> n(static_cast<std::size_t>(V.rows()), Eigen::Vector3d::Zero());
      for (Eigen::Index f = 0; f < F.rows(); ++f) {
        const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
        const Eigen::Vector3d fn = (b - a).cross(c - a);  // length = twice the area
        for (int k = 0; k < 3; ++k) n[static_cast<std::size_t>(F(f, k))] += fn;
      }
      normals_.resize(xyz_.size());
      for (std::size_t i = 0; i < n.size(); ++i) {
        const double len = n[i].norm();
        const Eigen::Vector3d u = len > 0 ? Eigen::Vector3d(n[i] / len) : Eigen::Vector3d(0, 0, 1);
        for (int c = 0; c < 3; ++c) normals_[i * 3 + c] = static_cast<float>(u(c));
      }
      return;
    }
    // Flat: every corner gets its own vertex carrying the face normal.
    xyz_.resize(static_cast<std::size_t>(F.rows()) * 9);
    normals_.resize(xyz_.size());
    index_.resize(static_cast<std::size_t>(F.rows()) * 3);
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
      Eigen::Vector3d fn = (b - a).cross(c - a);
      fn = fn.norm() > 0 ? Eigen::Vector3d(fn.normalized()) : Eigen::Vector3d(0, 0, 1);
      for (int k = 0; k < 3; ++k) {
        const std::size_t v = static_cast<std::size_t>(f) * 3 + k;
        for (int d = 0; d < 3; ++d) {
          xyz_[v * 3 + d] = static_cast<float>(V(F(f, k), d));
          normals_[v * 3 + d] = static_cast<float>(fn(d));
        }
        index_[v] = static_cast<GLuint>(v);
      }
    }
  }

  OSMesaContext context_ = nullptr;
  int width_ = 0, height_ = 0;
  std::vector<std::uint8_t> color_;
  std::vector<float> xyz_, normals_;
  std::vector<GLuint> index_, visible_;
  render_detail::SurfaceBoundary boundary_;
  std::vector<std::array<float, 4>> boxes_;
  std::vector<float> window_;
};

}  // namespace

std::unique_ptr<Renderer> make_osmesa_renderer() { return std::make_unique<OsMesaRenderer>(); }

}  // namespace autodt
