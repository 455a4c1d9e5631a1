// Light field distance (Chen et al. 2003, "On Visual Similarity Based 3D Model Retrieval"), as the
// released program 3DRetrieval v1.8 computes it: our notes in shared/specs/lfd.md.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "autodt/core/cancel.h"
#include "autodt/mesh/mesh.h"

namespace autodt {

class Renderer;

constexpr int kLfdLightFields = 10;
constexpr int kLfdViews = 10;
constexpr int kLfdBytesPerView = 47;  // 35 ART, 10 Fourier, circularity, eccentricity
constexpr int kLfdDescriptorBytes = kLfdLightFields * kLfdViews * kLfdBytesPerView;  // 4,700

// bytes[(light_field * 10 + view) * 47 + k]
struct LfdDescriptor {
  std::array<std::uint8_t, kLfdDescriptorBytes> bytes{};
};

// Descriptor of one mesh, rendered with `renderer` (one per thread).
LfdDescriptor lfd_descriptor(const MatrixX3d& V, const MatrixX3i& F, Renderer& renderer);

// Descriptors of many vertex arrays sharing one face list, in parallel (one renderer per thread;
// threads 0 = all cores). Reports progress (stage "lfd") and honours `cancel`.
std::vector<LfdDescriptor> lfd_descriptors(const std::vector<MatrixX3d>& shapes, const MatrixX3i& F,
                                           int threads = 0, const ProgressCallback& progress = {},
                                           const CancelToken* cancel = nullptr);

// The integer distance; 0 for identical descriptors, symmetric.
int lfd_distance(const LfdDescriptor& a, const LfdDescriptor& b);

// distances(i, j) = lfd_distance(a[i], b[j]), computed in parallel.
std::vector<std::vector<int>> lfd_distance_matrix(const std::vector<LfdDescriptor>& a,
                                                  const std::vector<LfdDescriptor>& b, int threads = 0,
                                                  const CancelToken* cancel = nullptr);

// Descriptor cache file (format documented in the implementation).
void write_lfd_descriptor(const std::filesystem::path& path, const LfdDescriptor& d);
LfdDescriptor read_lfd_descriptor(const std::filesystem::path& path);

}  // namespace autodt
