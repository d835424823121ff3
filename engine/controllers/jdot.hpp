// The three sources of Jdot qd for the Cartesian computed-torque law (section 5).
#pragma once

#include <memory>

#include "engine/controllers/controllers.hpp"

namespace osclab::detail {

/// Evaluates Jdot qd of a model at its current state:
///   Simbody:          the model's own bias term;
///   FiniteDifference: (J(q + qd h) - J(q - qd h)) qd / (2 h), h = 1e-6 s, on a private copy of
///                     the model (truncation O(h^2), rounding O(eps / h): about 1e-10);
///   AutoDiff:         nested forward-mode AD of the templated forward kinematics
///                     (engine/controllers/kinematics.hpp), exact to rounding.
/// Keeps the private model between calls; reset() drops it (the next call rebuilds it).
class JdotEvaluator {
 public:
  Vec evaluate(const Model& model, JdotSource source);
  void reset() { scratch_.reset(); }

 private:
  std::unique_ptr<Model> scratch_;
};

/// A private Model of the same description as `model`, built when missing or of another size.
void ensurePrivateModel(std::unique_ptr<Model>& scratch, const Model& model);

}  // namespace osclab::detail
