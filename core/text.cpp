#include "core/text.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace liftopt::core {

std::string format_number(double value, int digits) {
  if (!std::isfinite(value)) return "n/a";
  std::ostringstream os;
  const double a = std::abs(value);
  if (a != 0 && (a < 1e-3 || a >= 1e6)) {
    os.precision(digits - 1);
    os << std::scientific << value;
  } else {
    os.precision(digits);
    os << value;
  }
  return os.str();
}

std::string format_estimate(double mean, double stderr_value, int digits) {
  if (!std::isfinite(stderr_value)) return format_number(mean, digits);
  return format_number(mean, digits) + " ± " + format_number(stderr_value, 2);
}

std::string counted(long long n, std::string_view singular, std::string_view plural) {
  return std::to_string(n) + " " + std::string(n == 1 ? singular : plural);
}

std::string format_duration(double seconds, int digits) {
  if (std::isfinite(seconds) && std::abs(seconds) >= 60) return format_number(seconds / 60, digits) + " min";
  return format_number(seconds, digits) + " s";
}

std::string number_literal(double value) { return format_general(value, 17); }

std::string format_general(double value, int digits) {
  // std::to_chars with a precision is specified as printf's %.*g in the C locale: the bytes an ostream writes
  // with that precision, at a fraction of the cost (a VTK frame holds some 10^5 numbers)
  std::array<char, 64> buf;
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), value, std::chars_format::general, digits);
  if (r.ec == std::errc()) return std::string(buf.data(), r.ptr);
  std::ostringstream os;  // more digits than the buffer holds
  os.precision(digits);
  os << value;
  return os.str();
}

std::string format_full(double value) { return format_general(value, 9); }

namespace {

/// The length of the well-formed UTF-8 sequence at text[i] (RFC 3629, Table 3-7 of the Unicode standard), or 0.
std::size_t utf8_sequence_length(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char b0 = byte(i);
  if (b0 < 0x80) return 1;
  std::size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF) n = 2;
  else if (b0 >= 0xE0 && b0 <= 0xEF) n = 3, lo = b0 == 0xE0 ? 0xA0 : 0x80, hi = b0 == 0xED ? 0x9F : 0xBF;
  else if (b0 >= 0xF0 && b0 <= 0xF4) n = 4, lo = b0 == 0xF0 ? 0x90 : 0x80, hi = b0 == 0xF4 ? 0x8F : 0xBF;
  else return 0;
  if (i + n > text.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k)
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  return n;
}

}  // namespace


std::size_t invalid_utf8_at(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = utf8_sequence_length(text, i);
    if (n == 0) return i;
    i += n;
  }
  return std::string::npos;
}

std::string printable(std::string_view text) {
  std::string out;
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = utf8_sequence_length(text, i);
    const auto b = static_cast<unsigned char>(text[i]);
    if (n == 0 || (n == 1 && (b < 0x20 || b == 0x7F))) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", b);
      out += hex;
      ++i;
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
  }
  return out;
}

std::size_t display_columns(std::string_view text) {
  std::size_t n = 0;
  for (const unsigned char c : text) n += (c & 0xC0) != 0x80;  // every byte but a continuation byte starts a code point
  return n;
}

}  // namespace liftopt::core
