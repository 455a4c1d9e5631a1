#include "autodt/core/cancel.h"

#include "autodt/core/error.h"

namespace autodt {

void CancelToken::throw_if_cancelled() const {
  if (cancelled()) throw Cancelled();
}

}  // namespace autodt
