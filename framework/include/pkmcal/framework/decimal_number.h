#pragma once
// A fast path for reading plain decimal numbers ("-0.012345678901234567", "1.5e-05"), with the
// result std::from_chars gives: the correctly rounded double (round to nearest, ties to even).
// The readers of measurement files try it first and fall back to std::from_chars for
// everything it declines, so the fast path only ever has to be right or decline.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string_view>

namespace pkmcal {

namespace decimal_detail {

// 10^k for k = 0..27: exact in an x87 extended double (10^k = 5^k 2^k and 5^27 < 2^64).
inline constexpr long double kPowersOfTen[] = {1e0L,  1e1L,  1e2L,  1e3L,  1e4L,  1e5L,  1e6L,
                                               1e7L,  1e8L,  1e9L,  1e10L, 1e11L, 1e12L, 1e13L,
                                               1e14L, 1e15L, 1e16L, 1e17L, 1e18L, 1e19L, 1e20L,
                                               1e21L, 1e22L, 1e23L, 1e24L, 1e25L, 1e26L, 1e27L};
inline constexpr int kMaxPower = 27;

inline unsigned Digit(char c) { return static_cast<unsigned>(static_cast<unsigned char>(c)) - '0'; }

// If the 8 bytes at `p` are all decimal digits, their value (the first the most significant)
// into `*value`. Little-endian lanes: the first character is the lowest byte. Pairs of digits
// are combined in 16-bit lanes (10 a + b <= 99), then pairs of pairs in 32-bit lanes
// (100 ab + cd <= 9999), then the two halves; no lane ever carries into the next.
inline bool EightDigits(const char* p, std::uint64_t* value) {
  std::uint64_t v = 0;
  std::memcpy(&v, p, sizeof v);
  // Every byte 0x30..0x39: its high nibble is 3, and adding 6 leaves it 3 (0x3A..0x3F
  // would reach 4; a byte whose high nibble is not 3 fails the first test before any carry
  // it makes can matter).
  constexpr std::uint64_t kHigh = 0xF0F0F0F0F0F0F0F0u, kThrees = 0x3030303030303030u;
  if ((v & kHigh) != kThrees || ((v + 0x0606060606060606u) & kHigh) != kThrees) return false;
  v -= kThrees;
  v = (v * 10 + (v >> 8)) & 0x00FF00FF00FF00FFu;    // 4 lanes of 2 digits
  v = (v * 100 + (v >> 16)) & 0x0000FFFF0000FFFFu;  // 2 lanes of 4 digits
  *value = (v & 0xFFFFFFFFu) * 10000 + (v >> 32);   // 8 digits
  return true;
}

}  // namespace decimal_detail

/// The plain decimal number (as ParsePlainDecimal below describes it) that starts at `p`, read
/// up to the first character that cannot continue it (or `end`): stores its correctly rounded
/// double in `*value` and returns the end of the number; returns nullptr, leaving `*value`
/// alone, where ParsePlainDecimal would decline the text [p, that end). A reader that splits
/// fields as it converts takes the number and then checks what follows it (a separator), with
/// no second pass over the digits. Bytes before `end` may be read past the number.
inline const char* ParsePlainDecimalPrefix(const char* p, const char* const end, double* value) {
  if constexpr (std::numeric_limits<long double>::digits != 64 ||
                std::numeric_limits<long double>::radix != 2 ||
                std::endian::native != std::endian::little) {
    (void)p;
    (void)end;
    (void)value;
    return nullptr;
  } else {
    bool negative = false;
    if (p != end && *p == '-') {
      negative = true;
      ++p;
    }
    // The digits go into `significand` without the point and without leading zeros; the
    // count of those it holds decides whether it can have wrapped (more than 19).
    std::uint64_t significand = 0;
    const char* const integer_start = p;
    while (p != end && *p == '0') ++p;
    const char* const integer_digits = p;
    for (; p != end && decimal_detail::Digit(*p) < 10; ++p) {
      significand = significand * 10 + decimal_detail::Digit(*p);
    }
    if (p == integer_start) return nullptr;
    std::ptrdiff_t digits = p - integer_digits;
    int exponent = 0;  // of the last digit read
    if (p != end && *p == '.') {
      ++p;
      const char* const fraction_start = p;
      if (digits == 0) {
        while (p != end && *p == '0') ++p;  // a number below 1: its leading zeros
      }
      const char* const fraction_digits = p;
      std::uint64_t eight = 0;
      while (end - p >= 8 && decimal_detail::EightDigits(p, &eight)) {
        significand = significand * 100000000 + eight;
        p += 8;
      }
      for (; p != end && decimal_detail::Digit(*p) < 10; ++p) {
        significand = significand * 10 + decimal_detail::Digit(*p);
      }
      if (p == fraction_start) return nullptr;
      digits += p - fraction_digits;
      exponent = -static_cast<int>(p - fraction_start);
    }
    if (digits > 19 || (significand >> 63) != 0) return nullptr;
    if (p != end && (*p == 'e' || *p == 'E')) {
      ++p;
      bool negative_exponent = false;
      if (p != end && (*p == '-' || *p == '+')) {
        negative_exponent = *p == '-';
        ++p;
      }
      const char* const exponent_start = p;
      int written = 0;
      for (; p != end && decimal_detail::Digit(*p) < 10; ++p) {
        // More than 4 exponent digits decline before `written` could overflow.
        if (p - exponent_start == 4) return nullptr;
        written = written * 10 + static_cast<int>(decimal_detail::Digit(*p));
      }
      if (p == exponent_start) return nullptr;
      exponent += negative_exponent ? -written : written;
    }
    if (significand == 0) {
      *value = negative ? -0.0 : 0.0;
      return p;
    }
    if (exponent < -decimal_detail::kMaxPower || exponent > decimal_detail::kMaxPower) {
      return nullptr;
    }
    const long double m = static_cast<long double>(static_cast<std::int64_t>(significand));
    const long double scaled = exponent >= 0 ? m * decimal_detail::kPowersOfTen[exponent]
                                             : m / decimal_detail::kPowersOfTen[-exponent];
    // The extended value's significand: the low 8 bytes of its 10 (x86 is little-endian).
    std::uint64_t bits = 0;
    std::memcpy(&bits, &scaled, sizeof bits);
    if ((bits & 0x7FF) == 0x400) return nullptr;
    const double rounded = static_cast<double>(scaled);
    *value = negative ? -rounded : rounded;
    return p;
  }
}

/// Reads `text` if it is, in full, a plain decimal number: an optional '-', one or more digits,
/// optionally '.' and one or more digits, optionally 'e' or 'E', an optional sign and one to
/// four digits; at most 19 digits after the leading zeros, a significand below 2^63, and a
/// decimal exponent of the significand within +-27. Then stores the correctly rounded double in
/// `*value` (as std::from_chars would: the same bits, -0 included) and returns true. Returns false,
/// leaving `*value` alone, for anything else -- text std::from_chars reads, text it refuses, and
/// the rare number whose rounding the fast path cannot decide -- so that the caller can ask
/// std::from_chars.
///
/// How: the significand m < 2^63 and 10^|e| are exact in an x87 extended double
/// (64-bit significand), so m * 10^e or m / 10^e there is one rounding of the exact value, to
/// half an extended unit in the last place. Rounding that to double is then the correctly
/// rounded result unless the extended result lies exactly halfway between two doubles (its
/// low 11 bits 10000000000b), where the exact value may lie on either side: that case
/// declines. Where long double is not the x87 format, the fast path always declines.
inline bool ParsePlainDecimal(std::string_view text, double* value) {
  const char* const end = text.data() + text.size();
  double read = 0.0;
  if (ParsePlainDecimalPrefix(text.data(), end, &read) != end) return false;
  *value = read;
  return true;
}

}  // namespace pkmcal
