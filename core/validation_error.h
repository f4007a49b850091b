// The one error type the core throws for bad configuration. It names the
// field by its path in the job spec (so a user can find it in their JSON),
// the offending value and the range that would have been accepted.
#pragma once

#include <stdexcept>
#include <string>

namespace chute {

class ValidationError : public std::invalid_argument {
 public:
  ValidationError(std::string field, std::string value, std::string allowed);

  const std::string& field() const { return field_; }
  const std::string& value() const { return value_; }
  const std::string& allowed() const { return allowed_; }

 private:
  std::string field_, value_, allowed_;
};

// Helpers for the common checks; each throws ValidationError.
void require_positive(const char* field, double value);
void require_finite(const char* field, double value);
void require_non_negative(const char* field, double value);
void require_in_range(const char* field, double value, double lo, bool lo_open, double hi,
                      bool hi_open);
// An integer in [lo, hi].
void require_in_range(const char* field, long long value, long long lo, long long hi);

// Shortest round-trip text of a double, for error messages.
std::string format_number(double value);

}  // namespace chute
