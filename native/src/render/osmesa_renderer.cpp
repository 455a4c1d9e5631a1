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
#include <mutex>
#include <string>

#include "autodt/core/error.h"
#include "autodt/render/renderer.h"

namespace autodt {
namespace {

// Column-major 4x4 matrices, as glLoadMatrixd wants them.
using Mat4 = std::array<double, 16>;

struct ViewBasis {
  Eigen::Vector3d right, up, back;
};

ViewBasis view_basis(const OrthoCamera& camera) {
  Eigen::Vector3d back = camera.eye - camera.target;
  if (!(back.norm() > 0)) throw Error("renderer: camera eye and target coincide");
  back.normalize();
  Eigen::Vector3d up = camera.up;
  if (!(up.norm() > 0) || std::abs(back.dot(up.normalized())) > 1.0 - 1e-9) {
    // The view direction is parallel to `up`: take the world axis least aligned with it.
    const Eigen::Vector3d a = back.cwiseAbs();
    int axis = 0;
    if (a.y() < a(axis)) axis = 1;
    if (a.z() < a(axis)) axis = 2;
    up = Eigen::Vector3d::Unit(axis);
  }
  ViewBasis b;
  b.back = back;
  b.right = up.cross(back).normalized();
  b.up = back.cross(b.right);
  return b;
}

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

void check_mesh(const MatrixX3d& V, const MatrixX3i& F) {
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw Error("renderer: a face index lies outside the " + std::to_string(V.rows()) + " vertices");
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

  std::vector<Image> silhouettes(const MatrixX3d& V, const MatrixX3i& F, const std::vector<OrthoCamera>& cameras,
                                 int size) override {
    check_mesh(V, F);
    if (size < 1) throw Error("renderer: image size must be positive");
    make_current(size, size);
    upload(V, F);
    glDisable(GL_LIGHTING);
    glDisable(GL_CULL_FACE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glClearDepth(1.0);
    glEnableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, xyz_.data());

    std::vector<Image> images;
    images.reserve(cameras.size());
    depth_.resize(static_cast<std::size_t>(size) * size);
    for (const OrthoCamera& camera : cameras) {
      const ViewBasis b = view_basis(camera);
      load_matrices(camera, b, camera.half_extent, camera.half_extent);
      glClear(GL_DEPTH_BUFFER_BIT);
      if (!index_.empty()) glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(index_.size()), GL_UNSIGNED_INT, index_.data());
      glFinish();
      glReadPixels(0, 0, size, size, GL_DEPTH_COMPONENT, GL_FLOAT, depth_.data());
      Image image;
      image.width = image.height = size;
      image.channels = 1;
      image.pixels.resize(depth_.size());
      for (int y = 0; y < size; ++y) {  // GL rows run bottom to top
        const float* src = &depth_[static_cast<std::size_t>(size - 1 - y) * size];
        std::uint8_t* dst = image.at(0, y);
        for (int x = 0; x < size; ++x) dst[x] = src[x] < 1.0f ? 255 : 0;
      }
      images.push_back(std::move(image));
    }
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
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
  std::vector<float> depth_;
  std::vector<float> xyz_, normals_;
  std::vector<GLuint> index_;
};

}  // namespace

std::unique_ptr<Renderer> make_renderer() { return std::make_unique<OsMesaRenderer>(); }

}  // namespace autodt
