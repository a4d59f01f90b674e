#pragma once
// Where the fuzzers' choices come from: a seeded PRNG (`exoctl safety fuzz`, reproducible from the
// seed) or the bytes libFuzzer hands a target (coverage-guided). One generator serves both.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

namespace exoctl::fuzz {

class Draw {
 public:
  virtual ~Draw() = default;
  /// 32 bits; a byte source that has run out gives 0, and every choice below reads 0 as the
  /// benign one (no fault, no reset).
  virtual std::uint32_t bits() = 0;

  int below(int n) { return static_cast<int>(bits() % static_cast<std::uint32_t>(n)); }
  /// True with probability 1/n (false when the bytes have run out).
  bool one_in(int n) { return below(n) == n - 1; }
  double unit() { return bits() / 4294967296.0; }  ///< [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  /// A value a broken sensor, a bad cast or a bug could produce, around `scale`.
  double hostile(double scale) {
    switch (below(10)) {
      case 0:
        return 0.0;
      case 1:
        return std::numeric_limits<double>::quiet_NaN();
      case 2:
        return std::numeric_limits<double>::infinity();
      case 3:
        return -std::numeric_limits<double>::infinity();
      case 4:
        return 1e15;
      case 5:
        return -1e15;
      case 6:
        return std::numeric_limits<double>::denorm_min() * (1 + below(100));
      case 7:
        return std::nextafter(scale, std::numeric_limits<double>::infinity());
      case 8:
        return -std::nextafter(scale, std::numeric_limits<double>::infinity());
      default:
        return scale * uniform(-1e3, 1e3);
    }
  }
};

class RandomDraw final : public Draw {
 public:
  explicit RandomDraw(std::uint64_t seed) : rng_(seed) {}
  std::uint32_t bits() override { return static_cast<std::uint32_t>(rng_()); }

 private:
  std::mt19937_64 rng_;
};

/// libFuzzer's input, read front to back.
class BytesDraw final : public Draw {
 public:
  BytesDraw(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint32_t bits() override {
    std::uint32_t v = 0;
    const std::size_t n = size_ < sizeof v ? size_ : sizeof v;
    if (n > 0) std::memcpy(&v, data_, n);
    data_ += n, size_ -= n;
    return v;
  }
  /// The next 8 bytes as a double (any bit pattern: NaN, Inf, denormals); 0 once run out.
  double real() {
    double v = 0;
    if (size_ >= sizeof v) {
      std::memcpy(&v, data_, sizeof v);
      data_ += sizeof v, size_ -= sizeof v;
    } else {
      size_ = 0;
    }
    return v;
  }
  bool empty() const { return size_ == 0; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
};

}  // namespace exoctl::fuzz
