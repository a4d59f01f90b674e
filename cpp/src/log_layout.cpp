#include "exoctl/log_layout.hpp"

#include <algorithm>

#include "exoctl/params.hpp"

namespace exoctl {

void LogLayout::add(std::string name, int width, std::string unit, std::string frame,
                    Writer writer) {
  params::require(!name.empty(), "a log channel needs a name");
  params::require(width >= 1,
                  "log channel " + name + ": width must be >= 1, got " + std::to_string(width));
  params::require(static_cast<bool>(writer), "log channel " + name + " needs a writer");
  params::require(std::none_of(channels_.begin(), channels_.end(),
                               [&](const Channel& c) { return c.name == name; }),
                  "log channel " + name + " is declared twice");
  channels_.push_back({std::move(name), width_, width, std::move(unit), std::move(frame)});
  writers_.push_back(std::move(writer));
  width_ += width;
}

void LogLayout::write(double* row) const noexcept {
  for (std::size_t i = 0; i < writers_.size(); ++i) writers_[i](row + channels_[i].offset);
}

}  // namespace exoctl
