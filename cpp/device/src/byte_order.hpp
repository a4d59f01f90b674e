#pragma once
// Unsigned integers of n bytes in a buffer, whatever the host's byte order: little-endian for
// CANopen (CiA 301) and exoctl's device protocol, big-endian (network order) for ATI's RDT.
// The codecs' one copy (can.cpp, canopen.cpp, canopen_drive.cpp, netft.cpp, protocol.cpp).

#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace exoctl::device {

template <typename T = std::uint32_t>
T get_le(const std::uint8_t* p, std::size_t n = sizeof(T)) noexcept {
  static_assert(std::is_unsigned_v<T>);
  T v = 0;
  for (std::size_t i = 0; i < n; ++i) v = static_cast<T>(v | T{p[i]} << (8 * i));
  return v;
}

template <typename T = std::uint32_t>
T get_be(const std::uint8_t* p, std::size_t n = sizeof(T)) noexcept {
  static_assert(std::is_unsigned_v<T>);
  T v = 0;
  for (std::size_t i = 0; i < n; ++i) v = static_cast<T>(v << 8 | p[i]);
  return v;
}

inline void put_le(std::uint8_t* p, std::uint64_t v, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

inline void put_be(std::uint8_t* p, std::uint64_t v, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * (n - 1 - i)));
}

}  // namespace exoctl::device
