/// @file reader_numbers.h
/// @brief Numbers read from a sequence's text files, checked before they are converted: a
/// double outside int's range converted to int is undefined behaviour, so a file declaring a
/// resolution or an index of 10^12 must be refused, not cast.
#pragma once

#include <climits>
#include <cmath>

namespace hfr_egomotion
{
/// `v` as an int when it is a whole number in [lo, hi]; false otherwise (NaN, inf, a fraction,
/// out of range), `out` then untouched.
inline bool wholeNumber(double v, int lo, int hi, int& out)
{
  if (!(v >= lo && v <= hi) || v != std::floor(v))
    return false;
  out = static_cast<int>(v);
  return true;
}
}  // namespace hfr_egomotion
