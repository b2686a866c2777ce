#pragma once

// Reads what cdr_writer.hpp writes (docs/recording.md, "Schemas"): the 4-byte encapsulation
// header {0x00, 0x01, 0x00, 0x00} (XCDR1, little endian), then primitives each aligned to its
// own size counted from the byte after the header, strings as a uint32 length with the NUL,
// sequences as a uint32 count then the elements. Bounds-checked and never throws: the first
// fault is kept (what was expected, at which byte of the message) and every later read
// returns 0, so a decoder reads all fields and checks ok() once.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace teleop::mcap {

class CdrReader {
 public:
  CdrReader(const std::uint8_t* data, std::size_t size) noexcept : p_(data), n_(size) {
    static constexpr std::uint8_t kHeader[4] = {0x00, 0x01, 0x00, 0x00};  // CDR_LE
    if (n_ < 4 || std::memcmp(p_, kHeader, 4) != 0)
      fail("the CDR little-endian encapsulation header 00 01 00 00");
    else
      pos_ = 4;
  }
  std::uint8_t u8(const char* what) noexcept { return prim<std::uint8_t>(what); }
  std::uint16_t u16(const char* what) noexcept { return prim<std::uint16_t>(what); }
  std::uint32_t u32(const char* what) noexcept { return prim<std::uint32_t>(what); }
  std::uint64_t u64(const char* what) noexcept { return prim<std::uint64_t>(what); }
  std::int64_t i64(const char* what) noexcept { return prim<std::int64_t>(what); }
  double f64(const char* what) noexcept { return prim<double>(what); }
  /// A string of at most `bound` characters (its NUL not counted) into out.
  void string(std::string& out, std::size_t bound, const char* what) {
    const std::uint32_t len = u32(what);
    if (!ok()) return;
    if (len == 0 || len - 1 > bound || n_ - pos_ < len || p_[pos_ + len - 1] != 0) {
      fail(what);
      return;
    }
    out.assign(reinterpret_cast<const char*>(p_ + pos_), len - 1);
    pos_ += len;
  }
  /// sequence<float64, bound> into out[0, count); returns the count (0 after a fault).
  std::size_t f64_sequence(double* out, std::size_t bound, const char* what) noexcept {
    const std::uint32_t count = u32(what);
    if (!ok()) return 0;
    if (count > bound) {
      fail(what);
      return 0;
    }
    for (std::uint32_t i = 0; i < count; ++i) out[i] = f64(what);
    return ok() ? count : 0;
  }
  bool ok() const noexcept { return error_ == nullptr; }
  /// Every byte was read (a decoder of the whole message checks this too).
  bool done() const noexcept { return ok() && pos_ == n_; }
  /// What was expected where the fault is (nullptr when none).
  const char* error() const noexcept { return error_; }
  /// The byte of the message (header included) at which the fault is.
  std::size_t error_at() const noexcept { return error_at_; }
  /// The next byte to read (header included).
  std::size_t position() const noexcept { return pos_; }

 private:
  template <class T>
  T prim(const char* what) noexcept {
    if (!ok()) return T{};
    const std::size_t pad = (sizeof(T) - (pos_ - 4) % sizeof(T)) % sizeof(T);
    if (n_ - pos_ < pad + sizeof(T)) {
      fail(what);
      return T{};
    }
    pos_ += pad;
    T v;
    std::memcpy(&v, p_ + pos_, sizeof v);  // little-endian host, as CdrWriter
    pos_ += sizeof v;
    return v;
  }
  void fail(const char* what) noexcept {
    if (error_ != nullptr) return;
    error_ = what;
    error_at_ = pos_;
  }
  const std::uint8_t* p_;
  std::size_t n_, pos_ = 0;
  const char* error_ = nullptr;
  std::size_t error_at_ = 0;
};

}  // namespace teleop::mcap
