// What a run records at every control sample, its metrics, and CSV export.
#pragma once

#include <string>
#include <vector>

#include "engine/types.hpp"

namespace osclab {

/// One named quantity sampled at every control sample: `width` numbers per row.
struct Channel {
  std::string name;  // "q", "tau_cmd", "x_d", ...
  std::string unit;  // "rad", "N m", ... (for CSV headers and plot labels)
  int width = 1;
  std::vector<std::string> units;  // optional per-component units overriding `unit` (Pose x: m, m, m, rad, rad, rad)
  std::vector<double> data;  // row-major: sample k, component i at data[k * width + i]
};

/// Channels in the order they were added; all have the same number of rows.
/// Standard channels (written by simulate): t, q, qd, tau_cmd, tau, x, xd, and where a trajectory
/// is given q_d, qd_d, x_d, xd_d; e (the tracked error: q_d - q or x_d - x), manipulability,
/// condition.
class Recording {
 public:
  void addChannel(const std::string& name, const std::string& unit, int width);
  bool has(const std::string& name) const;
  const Channel& channel(const std::string& name) const;  // throws std::out_of_range naming the channel
  Channel& channel(const std::string& name);
  std::vector<std::string> channelNames() const;
  const std::vector<Channel>& channels() const { return channels_; }
  int rows() const;

  /// The channel as a (rows x width) matrix.
  Mat matrix(const std::string& name) const;

  /// CSV with a header naming each column and its unit ("t [s]", "q1 [rad]", ...).
  /// Written to a temporary file and renamed: the file is whole or absent. Throws on I/O errors.
  void writeCsv(const std::string& path) const;

 private:
  std::vector<Channel> channels_;
};

/// Summary numbers of a run, from the error channel e and the torque channel tau.
struct Metrics {
  double rmsError = 0;       // sqrt(mean ||e||^2)
  double maxError = 0;       // max ||e||
  double finalError = 0;     // ||e|| at the last sample
  double settlingTime = 0;   // 2%: first time after which ||e|| stays <= 2% of ||e(0)|| (NaN if never)
  double overshoot = 0;      // set-point runs: largest travel past the target along the step, % of the step
  double peakTorque = 0;     // max |tau_i| [N m]
  double torqueEffort = 0;   // integral of tau^T tau dt [N^2 m^2 s]
};

/// Metrics of a recording (channels t, e, tau). Overshoot needs x_d or q_d to know the step.
Metrics computeMetrics(const Recording& recording);

/// Writes `content` to `path` whole or not at all (temporary file, then rename).
void writeFileAtomically(const std::string& path, const std::string& content);

}  // namespace osclab
