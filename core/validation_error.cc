#include "core/validation_error.h"

#include <charconv>
#include <cmath>

namespace chute {

namespace {
std::string make_message(const std::string& field, const std::string& value,
                         const std::string& allowed) {
  return field + " = " + value + " is out of range: allowed " + allowed;
}
}  // namespace

ValidationError::ValidationError(std::string field, std::string value, std::string allowed)
    : std::invalid_argument(make_message(field, value, allowed)),
      field_(std::move(field)),
      value_(std::move(value)),
      allowed_(std::move(allowed)) {}

std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, res.ptr);
}

void require_finite(const char* field, double value) {
  if (!std::isfinite(value)) throw ValidationError(field, format_number(value), "a finite number");
}

void require_positive(const char* field, double value) {
  if (!(value > 0.0) || !std::isfinite(value))
    throw ValidationError(field, format_number(value), "(0, inf)");
}

void require_non_negative(const char* field, double value) {
  if (!(value >= 0.0) || !std::isfinite(value))
    throw ValidationError(field, format_number(value), "[0, inf)");
}

void require_in_range(const char* field, double value, double lo, bool lo_open, double hi,
                      bool hi_open) {
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) &&
                  (hi_open ? value < hi : value <= hi);
  if (!ok) {
    std::string range = std::string(lo_open ? "(" : "[") + format_number(lo) + ", " +
                        format_number(hi) + (hi_open ? ")" : "]");
    throw ValidationError(field, format_number(value), range);
  }
}

void require_in_range(const char* field, long long value, long long lo, long long hi) {
  if (value < lo || value > hi)
    throw ValidationError(field, std::to_string(value),
                          "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

}  // namespace chute
