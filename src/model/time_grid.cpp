#include "time_grid.hpp"

#include <charconv>
#include <cstring>
#include <string_view>

namespace tcpfinger {

namespace {
__extension__ typedef unsigned __int128 Wide;  // 17 digits of output_dt times k fit in 128 bits
}  // namespace

TimeGrid::TimeGrid(double dt) {
  // dt's shortest decimal, m x 10^e
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, dt, std::chars_format::scientific);
  const std::string_view s(buf, static_cast<std::size_t>(r.ptr - buf));
  const auto epos = s.find('e');
  Wide m = 0;
  int digits_after_point = 0;
  bool after_point = false;
  for (char ch : s.substr(0, epos)) {
    if (ch == '.') {
      after_point = true;
    } else {
      m = m * 10 + static_cast<unsigned>(ch - '0');
      digits_after_point += after_point;
    }
  }
  int e = 0;
  std::from_chars(s.data() + epos + 1 + (s[epos + 1] == '+'), s.data() + s.size(), e);
  mantissa_ = static_cast<unsigned long long>(m);
  exponent_ = e - digits_after_point;
}

double TimeGrid::operator()(long k) const {
  // m k exactly in integers, then "<digits>e<exponent>" rounded once by from_chars
  Wide p = static_cast<Wide>(mantissa_) * static_cast<Wide>(k);
  char text[96];
  char digits[48];
  char* end = digits + sizeof digits;
  char* d = end;
  do {
    *--d = static_cast<char>('0' + static_cast<int>(p % 10));
    p /= 10;
  } while (p != 0);
  const std::size_t nd = static_cast<std::size_t>(end - d);
  std::memcpy(text, d, nd);
  text[nd] = 'e';
  const auto r = std::to_chars(text + nd + 1, text + sizeof text, exponent_);
  double t = 0.0;
  std::from_chars(text, r.ptr, t);
  return t;
}

double GridTime(long k, double dt) { return TimeGrid(dt)(k); }

}  // namespace tcpfinger
