#pragma once

// Plain CDR as ROS 2 puts it on the wire and in its MCAP recordings (message encoding "cdr"):
// XCDR1 little endian after the 4-byte encapsulation header {0x00, 0x01, 0x00, 0x00}, each
// primitive aligned to its own size (8 for float64 and 64-bit integers, as Fast CDR's
// XCDRv1 does) counted from the byte after the header; a string is its uint32 length with
// the terminating NUL, then the bytes and the NUL; a sequence is its uint32 count, then the
// elements. Writes into a caller's fixed buffer: it never allocates.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

namespace teleop::mcap {

class CdrWriter {
 public:
  /// Starts at buf with the encapsulation header; capacity in bytes.
  CdrWriter(std::uint8_t* buf, std::size_t capacity) noexcept : buf_(buf), cap_(capacity) {
    static constexpr std::uint8_t kHeader[4] = {0x00, 0x01, 0x00, 0x00};  // CDR_LE
    raw(kHeader, 4);
  }
  void u8(std::uint8_t v) noexcept { prim(v); }
  void u16(std::uint16_t v) noexcept { prim(v); }
  void u32(std::uint32_t v) noexcept { prim(v); }
  void u64(std::uint64_t v) noexcept { prim(v); }
  void i32(std::int32_t v) noexcept { prim(v); }
  void i64(std::int64_t v) noexcept { prim(v); }
  void f64(double v) noexcept { prim(v); }
  void string(std::string_view s) noexcept {
    u32(static_cast<std::uint32_t>(s.size() + 1));
    raw(s.data(), s.size());
    const std::uint8_t nul = 0;
    raw(&nul, 1);
  }
  /// sequence<float64>: the count, then the values (aligned to 8 when there are any).
  void f64_sequence(const double* v, std::size_t n) noexcept {
    u32(static_cast<std::uint32_t>(n));
    for (std::size_t i = 0; i < n; ++i) f64(v[i]);
  }
  /// Bytes written, header included; 0 when the buffer was too small (nothing valid).
  std::size_t size() const noexcept { return ok_ ? n_ : 0; }

 private:
  template <class T>
  void prim(T v) noexcept {
    const std::size_t pad = (sizeof(T) - (n_ - 4) % sizeof(T)) % sizeof(T);
    static constexpr std::uint8_t kZero[8] = {};
    raw(kZero, pad);
    raw(&v, sizeof v);  // little-endian host (x86-64, aarch64)
  }
  void raw(const void* p, std::size_t k) noexcept {
    if (!ok_ || cap_ - n_ < k) {
      ok_ = false;
      return;
    }
    std::memcpy(buf_ + n_, p, k);
    n_ += k;
  }
  std::uint8_t* buf_;
  std::size_t cap_, n_ = 0;
  bool ok_ = true;
};

static_assert(sizeof(double) == 8);
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "CdrWriter copies host-order values");

}  // namespace teleop::mcap
