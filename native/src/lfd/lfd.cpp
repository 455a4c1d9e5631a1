// Light field descriptors: normalisation, the 100 silhouettes, batches in parallel, the cache file.
#include "autodt/lfd/lfd.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <exception>
#include <fstream>
#include <iterator>
#include <mutex>
#include <string>
#include <thread>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "lfd_features.h"
#include "lfd_parallel.h"

namespace autodt {

MatrixX3d lfd_normalize(const MatrixX3d& V, const MatrixX3i& F) {
  if (F.rows() == 0) throw Error("lfd: the mesh has no faces");
  if (F.minCoeff() < 0 || F.maxCoeff() >= V.rows())
    throw Error("lfd: a face index lies outside the " + std::to_string(V.rows()) + " vertices");
  Eigen::RowVector3d lo = V.row(F(0, 0)), hi = lo;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      lo = lo.cwiseMin(V.row(F(f, k)));
      hi = hi.cwiseMax(V.row(F(f, k)));
    }
  if (!lo.allFinite() || !hi.allFinite()) throw Error("lfd: the mesh has a non-finite vertex");
  const Eigen::RowVector3d centre = (lo + hi) / 2;
  const double side = (hi - lo).maxCoeff();
  const double scale = side > 0 ? 1.0 / side : 1.0;
  return ((V.rowwise() - centre) * scale).eval();
}

std::vector<Image> lfd_silhouettes(const MatrixX3d& V, const MatrixX3i& F, Renderer& renderer) {
  const MatrixX3d normalized = lfd_normalize(V, F);
  std::vector<OrthoCamera> cameras;
  cameras.reserve(kLfdLightFields * kLfdViews);
  for (int lf = 0; lf < kLfdLightFields; ++lf)
    for (int v = 0; v < kLfdViews; ++v) {
      OrthoCamera c;
      c.eye = lfd_camera(lf, v);
      c.target = Eigen::Vector3d::Zero();
      c.up = Eigen::Vector3d::UnitY();
      c.half_extent = 1.0;
      cameras.push_back(c);
    }
  return renderer.silhouettes(normalized, F, cameras, kLfdImageSize);
}

LfdDescriptor lfd_descriptor_from_silhouettes(const std::vector<Image>& silhouettes) {
  if (silhouettes.size() != static_cast<std::size_t>(kLfdLightFields * kLfdViews))
    throw Error("lfd: expected " + std::to_string(kLfdLightFields * kLfdViews) + " silhouettes, got " +
                std::to_string(silhouettes.size()));
  const int size = silhouettes.front().width;
  for (const Image& im : silhouettes)
    if (im.width != size || im.height != size || im.channels != 1 || size < 3 ||
        im.pixels.size() != static_cast<std::size_t>(size) * size)
      throw Error("lfd: silhouettes must be square 1-channel images of one size (at least 3 x 3)");
  LfdDescriptor d;
  std::array<lfd_detail::Mask, kLfdViews> masks;
  for (int lf = 0; lf < kLfdLightFields; ++lf) {
    for (int v = 0; v < kLfdViews; ++v) {
      const Image& im = silhouettes[static_cast<std::size_t>(lf * kLfdViews + v)];
      lfd_detail::Mask& m = masks[v];
      m.size = size;
      m.fg.resize(static_cast<std::size_t>(size) * size);
      for (int y = 0; y < size; ++y) {  // back to GL's bottom-to-top rows
        const std::uint8_t* src = im.at(0, size - 1 - y);
        std::uint8_t* dst = &m.fg[static_cast<std::size_t>(y) * size];
        for (int x = 0; x < size; ++x) dst[x] = src[x] != 0;
      }
    }
    lfd_detail::describe_light_field(masks, &d.bytes[static_cast<std::size_t>(lf) * kLfdViews * kLfdBytesPerView]);
  }
  return d;
}

LfdDescriptor lfd_descriptor(const MatrixX3d& V, const MatrixX3i& F, Renderer& renderer) {
  return lfd_descriptor_from_silhouettes(lfd_silhouettes(V, F, renderer));
}

namespace {

template <class GetMesh>
std::vector<LfdDescriptor> descriptors_parallel(std::size_t n, const GetMesh& get, int threads,
                                                const ProgressCallback& progress, const CancelToken* cancel) {
  std::vector<LfdDescriptor> out(n);
  std::mutex progress_mutex;
  std::atomic<long> done{0};
  const auto start = std::chrono::steady_clock::now();
  lfd_detail::parallel_for(n, threads, cancel, [&](auto next) {
    std::unique_ptr<Renderer> renderer = make_renderer();
    for (std::size_t i; next(i);) {
      const auto& [V, F] = get(i);
      out[i] = lfd_descriptor(V, F, *renderer);
      const long finished = ++done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        ProgressEvent e;
        e.stage = "lfd";
        e.iteration = finished;
        e.total = static_cast<long>(n);
        e.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        e.eta_s = e.elapsed_s / finished * (static_cast<double>(n) - finished);
        progress(e);
      }
    }
  });
  return out;
}

}  // namespace

std::vector<LfdDescriptor> lfd_descriptors(const std::vector<MatrixX3d>& shapes, const MatrixX3i& F, int threads,
                                           const ProgressCallback& progress, const CancelToken* cancel) {
  return descriptors_parallel(
      shapes.size(), [&](std::size_t i) { return std::pair<const MatrixX3d&, const MatrixX3i&>(shapes[i], F); },
      threads, progress, cancel);
}

std::vector<LfdDescriptor> lfd_descriptors(const std::vector<Mesh>& meshes, int threads,
                                           const ProgressCallback& progress, const CancelToken* cancel) {
  return descriptors_parallel(
      meshes.size(),
      [&](std::size_t i) { return std::pair<const MatrixX3d&, const MatrixX3i&>(meshes[i].V, meshes[i].F); },
      threads, progress, cancel);
}

// ------------------------------------------------------------------------------------------------
// Cache file: magic, version, byte count, bytes (see lfd.h).
namespace {
constexpr char kMagic[8] = {'A', 'U', 'T', 'O', 'D', 'T', 'L', 'F'};
constexpr std::uint32_t kVersion = 1;

void put_u32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
std::uint32_t get_u32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}
}  // namespace

void write_lfd_descriptor(const std::filesystem::path& path, const LfdDescriptor& d) {
  std::string s(kMagic, sizeof kMagic);
  put_u32(s, kVersion);
  put_u32(s, kLfdDescriptorBytes);
  s.append(reinterpret_cast<const char*>(d.bytes.data()), d.bytes.size());
  write_file_atomically(path, s);
}

LfdDescriptor read_lfd_descriptor(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": no such file or not readable");
  // Read at most one byte more than a descriptor file has, whatever the file's size.
  std::string s(16 + kLfdDescriptorBytes + 1, '\0');
  in.read(s.data(), static_cast<std::streamsize>(s.size()));
  s.resize(static_cast<std::size_t>(in.gcount()));
  if (s.size() < 16 || std::memcmp(s.data(), kMagic, sizeof kMagic) != 0)
    throw Error(path.string() + ": not an autodt LFD descriptor file (bad magic)");
  if (get_u32(s, 8) != kVersion)
    throw Error(path.string() + ": LFD descriptor format version " + std::to_string(get_u32(s, 8)) +
                " is not supported (expected " + std::to_string(kVersion) + ")");
  if (get_u32(s, 12) != kLfdDescriptorBytes || s.size() != 16 + static_cast<std::size_t>(kLfdDescriptorBytes))
    throw Error(path.string() + ": truncated or malformed LFD descriptor (expected " +
                std::to_string(16 + kLfdDescriptorBytes) + " bytes, got " + std::to_string(s.size()) + ")");
  LfdDescriptor d;
  std::memcpy(d.bytes.data(), s.data() + 16, d.bytes.size());
  return d;
}

}  // namespace autodt
