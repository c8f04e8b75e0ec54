#pragma once
// The integer type of a sample width, for the decoders of raw pixel data (TIFF
// strips, .npy arrays, NumPy arrays in memory).
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace cellfield::io {

// f(T{}) with T the signed (Signed) or unsigned integer of `bytes` bytes: 1, 2,
// 4, else 8.
template <bool Signed, class F>
decltype(auto) with_integer_type(std::size_t bytes, F&& f) {
  switch (bytes) {
    case 1:
      return f(std::conditional_t<Signed, std::int8_t, std::uint8_t>{});
    case 2:
      return f(std::conditional_t<Signed, std::int16_t, std::uint16_t>{});
    case 4:
      return f(std::conditional_t<Signed, std::int32_t, std::uint32_t>{});
    default:
      return f(std::conditional_t<Signed, std::int64_t, std::uint64_t>{});
  }
}

}  // namespace cellfield::io
