// Timings behind scripts/bench-lfd.sh: descriptor extraction (rendering and features separately),
// pair comparisons and a full distance matrix. Prints one "key value" line per measurement.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "autodt/core/error.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/shape_set.h"

using namespace autodt;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// CPU time of the calling thread: steadier than wall time on a shared machine.
double thread_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

int usage() {
  std::fprintf(stderr,
               "usage: bench_lfd descriptor MESH [REPEATS [software|osmesa]]\n"
               "       bench_lfd compare SET [PAIRS]\n"
               "       bench_lfd matrix SET_A SET_B COUNT THREADS\n");
  return 2;
}

// Median time of one descriptor, split into rendering and features (one thread, one renderer):
// the default renderer (silhouettes by the CPU rasteriser) or OSMesa's.
int bench_descriptor(const std::string& path, int repeats, const std::string& backend) {
  if (backend != "software" && backend != "osmesa") return usage();
  const Mesh mesh = read_mesh(path);
  auto renderer = backend == "osmesa" ? make_osmesa_renderer() : make_renderer();
  lfd_descriptor(mesh.V, mesh.F, *renderer);  // warm up: context, shader compilation
  std::vector<double> render, features, total, cpu_render, cpu_features;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = Clock::now();
    const double c0 = thread_cpu_s();
    const auto views = lfd_silhouettes(mesh.V, mesh.F, *renderer);
    const double r = seconds_since(t0);
    const double c1 = thread_cpu_s();
    const auto t1 = Clock::now();
    const LfdDescriptor d = lfd_descriptor_from_silhouettes(views);
    const double f = seconds_since(t1);
    cpu_render.push_back(c1 - c0);
    cpu_features.push_back(thread_cpu_s() - c1);
    render.push_back(r);
    features.push_back(f);
    total.push_back(r + f);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::printf("faces %ld\nrender_ms %.1f\nfeatures_ms %.1f\ndescriptor_ms %.1f\nrender_cpu_ms %.1f\nfeatures_cpu_ms %.1f\n",
              static_cast<long>(mesh.F.rows()), 1e3 * median(render), 1e3 * median(features), 1e3 * median(total),
              1e3 * median(cpu_render), 1e3 * median(cpu_features));
  return 0;
}

// Microseconds per lfd_distance over all ordered pairs of a set's descriptors, repeated to `pairs`.
int bench_compare(const std::string& folder, long pairs) {
  const ShapeSet set = load_shape_set(folder, ShapeSetOptions{1});
  std::vector<MatrixX3d> shapes(set.shapes.begin(), set.shapes.begin() + std::min(8, set.size()));
  const auto d = lfd_descriptors(shapes, set.F);
  long n = 0;
  long checksum = 0;
  const auto t0 = Clock::now();
  const double c0 = thread_cpu_s();
  while (n < pairs)
    for (std::size_t i = 0; i < d.size() && n < pairs; ++i)
      for (std::size_t j = 0; j < d.size() && n < pairs; ++j, ++n) checksum += lfd_distance(d[i], d[j]);
  const double s = seconds_since(t0), cpu = thread_cpu_s() - c0;
  // The same through the matrix (descriptors packed once), on one thread.
  const int rounds = static_cast<int>(std::max<long>(1, pairs / static_cast<long>(d.size() * d.size())));
  const auto t1 = Clock::now();
  const double c1 = thread_cpu_s();
  for (int r = 0; r < rounds; ++r) checksum += lfd_distance_matrix(d, d, 1)[0][1];
  const double sm = seconds_since(t1), cpum = thread_cpu_s() - c1;
  const double matrix_pairs = static_cast<double>(rounds) * d.size() * d.size();
  std::printf("pairs %ld\ncompare_us %.2f\ncompare_cpu_us %.2f\nmatrix_compare_us %.2f\nmatrix_compare_cpu_us %.2f\nchecksum %ld\n",
              n, 1e6 * s / n, 1e6 * cpu / n, 1e6 * sm / matrix_pairs, 1e6 * cpum / matrix_pairs, checksum);
  return 0;
}

// Wall time of descriptors for the first COUNT shapes of each set plus their distance matrix.
int bench_matrix(const std::string& a_folder, const std::string& b_folder, int count, int threads) {
  const ShapeSet a = load_shape_set(a_folder, ShapeSetOptions{1});
  const ShapeSet b = load_shape_set(b_folder, ShapeSetOptions{1});
  const std::vector<MatrixX3d> sa(a.shapes.begin(), a.shapes.begin() + std::min(count, a.size()));
  const std::vector<MatrixX3d> sb(b.shapes.begin(), b.shapes.begin() + std::min(count, b.size()));
  const auto t0 = Clock::now();
  const auto da = lfd_descriptors(sa, a.F, threads);
  const auto db = lfd_descriptors(sb, b.F, threads);
  const double descriptors = seconds_since(t0);
  const auto t1 = Clock::now();
  const auto m = lfd_distance_matrix(da, db, threads);
  const double matrix = seconds_since(t1);
  long sum = 0;
  for (const auto& row : m)
    for (int v : row) sum += v;
  std::printf("shapes %zu x %zu\nthreads %d\ndescriptors_s %.2f\nmatrix_s %.3f\ntotal_s %.2f\nmean_lfd %.0f\n", sa.size(),
              sb.size(), threads, descriptors, matrix, descriptors + matrix,
              static_cast<double>(sum) / (static_cast<double>(sa.size()) * sb.size()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::vector<std::string> a(argv + 1, argv + argc);
    if (a.size() >= 2 && a.size() <= 4 && a[0] == "descriptor")
      return bench_descriptor(a[1], a.size() > 2 ? std::stoi(a[2]) : 10, a.size() > 3 ? a[3] : "software");
    if (a.size() >= 2 && a[0] == "compare") return bench_compare(a[1], a.size() > 2 ? std::stol(a[2]) : 20000);
    if (a.size() == 5 && a[0] == "matrix") return bench_matrix(a[1], a[2], std::stoi(a[3]), std::stoi(a[4]));
    return usage();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_lfd: %s\n", e.what());
    return 1;
  }
}
