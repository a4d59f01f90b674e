#pragma once
// The log's channels, each declared once: name, width, unit, frame and the writer that puts its
// values into a row. The simulation and the device runner build their layout from the same
// declarations (SupervisedStep::declare_channels and each Controller's declare_channels), so the
// names, the offsets and the values written cannot drift apart.
//
// add() runs before a loop starts (it allocates); write() runs in the cycle: noexcept and
// allocation-free (each writer copies values the loop already holds).

#include <functional>
#include <string>
#include <vector>

namespace exoctl {

class LogLayout {
 public:
  struct Channel {
    std::string name;
    int offset = 0, width = 0;  ///< columns of the row
    std::string unit, frame;
  };
  /// Writes the channel's `width` values at `values`; noexcept and allocation-free.
  using Writer = std::function<void(double* values)>;

  /// Appends a channel after the last one; throws std::invalid_argument on an empty or repeated
  /// name, a width below 1 or a missing writer.
  void add(std::string name, int width, std::string unit, std::string frame, Writer writer);
  /// Writes every channel into `row` (width() values).
  void write(double* row) const noexcept;

  const std::vector<Channel>& channels() const noexcept { return channels_; }
  int width() const noexcept { return width_; }

 private:
  std::vector<Channel> channels_;
  std::vector<Writer> writers_;
  int width_ = 0;
};

}  // namespace exoctl
