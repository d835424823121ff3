// What a recorded run did to a held task: the largest task error and the joints' largest travel.
#pragma once

#include <algorithm>

#include "engine/simulation.hpp"

namespace osclab::test {

struct TaskHold {
  double worstError = 0;  // max over samples of |e|
  double moved = 0;       // max over samples of |q - q(0)|
};

inline TaskHold taskHold(const SimulationResult& r) {
  const Mat e = r.recording.matrix("e"), q = r.recording.matrix("q");
  TaskHold h;
  for (int k = 0; k < e.rows(); ++k) {
    h.worstError = std::max(h.worstError, e.row(k).norm());
    h.moved = std::max(h.moved, (q.row(k) - q.row(0)).norm());
  }
  return h;
}

}  // namespace osclab::test
