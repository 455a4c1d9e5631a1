// Light field distance (Chen et al. 2003, "On Visual Similarity Based 3D Model Retrieval"), as the
// released program 3DRetrieval v1.8 computes it: our notes in shared/specs/lfd.md.
#pragma once

//
// Pipeline: normalise the model (bounding-box centre to the origin, largest side 1; no rotation),
// render 256 x 256 orthographic silhouettes of [-1, 1]^2 from the original program's 10 light fields
// x 10 cameras (one of each antipodal pair of a dodecahedron), describe each silhouette by 47 bytes
// (35 ART magnitudes, 10 Fourier magnitudes of the contour's centroid distance, circularity,
// eccentricity), and compare two models by the minimum, over 10 x 10 light-field pairs and the 60
// rotations of the dodecahedron, of the summed per-view costs.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "autodt/core/cancel.h"
#include "autodt/mesh/mesh.h"
#include "autodt/render/renderer.h"

namespace autodt {

constexpr int kLfdLightFields = 10;
constexpr int kLfdViews = 10;
constexpr int kLfdCameras = 20;    // dodecahedron vertices per light field; views 0..9 are rendered
constexpr int kLfdRotations = 60;  // rotations of the dodecahedron
constexpr int kLfdImageSize = 256;
constexpr int kLfdArtBytes = 35;
constexpr int kLfdFourierBytes = 10;
constexpr int kLfdBytesPerView = 47;  // 35 ART, 10 Fourier, circularity, eccentricity
constexpr int kLfdDescriptorBytes = kLfdLightFields * kLfdViews * kLfdBytesPerView;  // 4,700

// bytes[(light_field * 10 + view) * 47 + k]
struct LfdDescriptor {
  std::array<std::uint8_t, kLfdDescriptorBytes> bytes{};
};

// Camera `camera` (0..19) of light field `light_field` (0..9), the original program's numbers
// (radius about 1.07). Camera 10 + k is antipodal to one of cameras 0..9 (see lfd_rotations()[0]).
// Throws UsageError for indices out of range.
Eigen::Vector3d lfd_camera(int light_field, int camera);

// rotations[r][c]: the rendered view (0..9) of model B that faces camera c (0..19) of model A under
// rotation r; rotations[0] is the identity on views 0..9 and maps camera 10 + k to the view of its
// antipode. The distance uses entries 0..9.
const std::array<std::array<int, kLfdCameras>, kLfdRotations>& lfd_rotations();

// The normalised model the cameras look at: V translated so that the centre of the bounding box of
// the vertices used by F is the origin, and scaled so that its largest side is 1. A model with no
// extent (all used vertices equal) is only translated. Throws autodt::Error when F has no faces or
// an index out of range.
MatrixX3d lfd_normalize(const MatrixX3d& V, const MatrixX3i& F);

// The 100 silhouettes the descriptor is computed from, image light_field * 10 + view, each
// 256 x 256, 255 = foreground, rows top to bottom (`autodt lfd-views` writes them).
std::vector<Image> lfd_silhouettes(const MatrixX3d& V, const MatrixX3i& F, Renderer& renderer);

// The descriptor of 100 silhouettes as lfd_silhouettes() returns them (any size, square, the same
// for all). An empty silhouette gives 47 zero bytes. Throws autodt::Error for a wrong image count.
LfdDescriptor lfd_descriptor_from_silhouettes(const std::vector<Image>& silhouettes);

// Descriptor of one mesh, rendered with `renderer` (one per thread).
LfdDescriptor lfd_descriptor(const MatrixX3d& V, const MatrixX3i& F, Renderer& renderer);

// Descriptors of many vertex arrays sharing one face list, in parallel (one renderer per thread;
// threads 0 = all cores). Reports progress (stage "lfd") and honours `cancel`.
// `progress` is called after each finished shape, from worker threads, one call at a time.
// Throws autodt::Cancelled when cancelled (between shapes), or the first error of any shape.
std::vector<LfdDescriptor> lfd_descriptors(const std::vector<MatrixX3d>& shapes, const MatrixX3i& F,
                                           int threads = 0, const ProgressCallback& progress = {},
                                           const CancelToken* cancel = nullptr);

// The same for meshes with their own face lists.
std::vector<LfdDescriptor> lfd_descriptors(const std::vector<Mesh>& meshes, int threads = 0,
                                           const ProgressCallback& progress = {},
                                           const CancelToken* cancel = nullptr);

// Cost of comparing view `a` with view `b` (47 bytes each): L1 of the ART bytes + 2 x L1 of the
// Fourier bytes + 2 x |circularity difference| + |eccentricity difference|.
int lfd_view_cost(const std::uint8_t* a, const std::uint8_t* b);

// The integer distance: the minimum over light fields la of a, lb of b and rotations r of
// sum over views m of lfd_view_cost(a[la][m], b[lb][lfd_rotations()[r][m]]). 0 for identical
// descriptors, symmetric.
int lfd_distance(const LfdDescriptor& a, const LfdDescriptor& b);

// distances(i, j) = lfd_distance(a[i], b[j]), computed in parallel (threads 0 = all cores).
// Reports progress (stage "lfd_distances", one iteration per row of a) at most every 0.2 s, from
// worker threads, one call at a time. Throws autodt::Cancelled when cancelled (between rows).
std::vector<std::vector<int>> lfd_distance_matrix(const std::vector<LfdDescriptor>& a,
                                                  const std::vector<LfdDescriptor>& b, int threads = 0,
                                                  const CancelToken* cancel = nullptr,
                                                  const ProgressCallback& progress = {});

// Descriptor cache file (.lfd), 4,716 bytes: the 8 bytes "AUTODTLF", a little-endian uint32 format
// version (1), a little-endian uint32 byte count (4,700), then the descriptor bytes in the order of
// LfdDescriptor::bytes. Written atomically. read_lfd_descriptor throws autodt::Error naming the
// file when it is missing, truncated, or not such a file.
void write_lfd_descriptor(const std::filesystem::path& path, const LfdDescriptor& d);
LfdDescriptor read_lfd_descriptor(const std::filesystem::path& path);

}  // namespace autodt
