#include "autodt/core/error.h"
#include "autodt/eval/baselines.h"

namespace autodt::eval {

std::vector<int> nearest_lfd(const std::vector<LfdDescriptor>& inputs, const std::vector<LfdDescriptor>& targets,
                             std::vector<int>* distances, int threads, const CancelToken* cancel) {
  if (targets.empty()) throw Error("nearest LFD: the target set is empty");
  const auto d = lfd_distance_matrix(inputs, targets, threads, cancel);
  std::vector<int> best(inputs.size(), 0);
  if (distances) distances->assign(inputs.size(), 0);
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    for (std::size_t j = 1; j < targets.size(); ++j)
      if (d[i][j] < d[i][best[i]]) best[i] = static_cast<int>(j);
    if (distances) (*distances)[i] = d[i][best[i]];
  }
  return best;
}

}  // namespace autodt::eval
