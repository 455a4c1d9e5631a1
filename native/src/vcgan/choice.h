// The choice of a model's transfer method by measured figures, no ground truth (issue 21): each
// candidate transfers source shapes held out of every fitted stage, and is judged by one of two
// measures of its results.
//
//   error      the mean rigid error (autodt/eval/evaluate.h) of each result against the held-out
//              source shape's partner by the pose correspondence (a target shape held out with it)
//   agreement  how the results' light field views changed from the target's rest against how the
//              source shapes' views changed from the source's rest: the relative view distance of
//              each source shape to its own result (autodt/match/correspondence.h), in the units of
//              the same distance of the source shapes to their partners (1: the result looks posed
//              as much like its source as the partner does)
//
// The error is the sharper judge where the partners are the poses (sets that sample the same
// motions), but a partner is only the nearest pose the target set holds, and the error favours what
// is fitted to the correspondence that chose the partners (retrieval, the networks, the examples)
// over a transfer that reproduces the source's pose: between two different dances (the robots)
// retrieval's error is the least, and between sets of independent gait poses (the elephant pair) the
// networks', both far worse than direct transfer against the truth. The agreement needs no partner,
// so it judges first: the candidate whose results agree best wins, unless others agree as well up to
// chance (the mean of their per-pair differences within 2 standard errors of it); among those the
// least error wins, but a candidate fitted to nothing (direct transfer) before those fitted to the
// partners (retrieval, the networks), which the error against those partners favours: on the builds
// pair the networks' held-out error was 0.0069 against direct transfer's 0.0084, their agreements
// alike, and against the truth 0.0055 against 0.0045. Where even the best agreement is below 1 / 1.5 of the partners', the partners
// are not the poses and the error is not consulted.
// A candidate may refine another (the blend refines direct transfer: the same where direct transfer
// carries the examples' motion, the networks where it does not). The agreement cannot judge a
// refinement: what it changes is a part the source lacks, whose silhouette no source shape shows,
// so the agreement always prefers leaving it still (the elephant: direct 0.96, the blend 0.99,
// against the truth 0.0075 and 0.0063). A refinement takes its base's place when the base is chosen,
// the partners are trusted, and its error is below the base's by more than chance (the mean of the
// per-pair differences beyond 2 standard errors of it). Private to autodt_vcgan; the choice stage in
// train.cpp records the result.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "autodt/core/cancel.h"
#include "autodt/mesh/mesh.h"
#include "autodt/vcgan/model.h"

namespace autodt::vcgan {

struct CandidateScore {
  double error = 0;      // mean rigid error against the partners
  double agreement = 0;  // mean relative view distance to the sources, in partner units (see above)
};

struct ChoiceCandidate {
  std::string name;
  TransferMethod method;
  std::string refines;  // the candidate it refines (judged by the error against it), or empty
  bool fitted_to_partners = false;  // fitted to the correspondence whose partners judge the error
};

struct TransferChoice {
  std::map<std::string, CandidateScore> candidates;  // by candidate name
  // Whether the partners were trusted to judge at all (false: the sets share few poses).
  bool partners_judge = true;
  // With trusted partners, the candidates whose agreement chance cannot tell from the best's (the
  // best among them); the error chose among them. Empty when the partners were not trusted.
  std::vector<std::string> tied;
  // Whether the tied held candidates fitted to the partners and others not, and the latter were
  // preferred (the least error among them).
  bool unfitted_preferred = false;
  std::string chosen;
  // The candidate the chosen one refines, where a refinement took its base's place; else empty.
  std::string refined;
};

// held_sources  #H source shapes of the model's source (#V_S by 3 each), partners #H target shapes
// (#V_T by 3), the i-th the partner of the i-th; candidates: the methods the model holds, a
// refinement after the candidate it refines.
// step(done, total) is called after each transfer and each light field descriptor; cancel is polled
// between them. Throws autodt::Cancelled, and what TransferModel::transfer and the descriptors throw;
// autodt::UsageError when #H < 1, the lists' sizes differ, candidates is empty or has no candidate
// judged by the agreement, or a refinement names no candidate before it.
TransferChoice choose_transfer(const TransferModel& model, const std::vector<MatrixX3d>& held_sources,
                               const std::vector<MatrixX3d>& partners, const std::vector<ChoiceCandidate>& candidates,
                               int threads,
                               const std::function<void(int, int)>& step, const CancelToken* cancel);

}  // namespace autodt::vcgan
