// Errors in a job spec other than a value out of range (that one is the
// core's chute::ValidationError). Each message is one line that names the
// field, so a front end can print it as it is.
#pragma once

#include <stdexcept>
#include <string>

namespace chute::job {

// The text is not JSON, or not JSON for a JobSpec (unknown field, wrong type).
class SpecParseError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A field without a default was left out. what() is "<field> is required".
class MissingFieldError : public std::invalid_argument {
 public:
  explicit MissingFieldError(std::string field)
      : std::invalid_argument(field + " is required"), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

}  // namespace chute::job
