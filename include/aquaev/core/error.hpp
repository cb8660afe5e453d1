#pragma once
/// \file The exception types that the command-line program turns into one-line errors (exit code
/// 2).

#include <stdexcept>
#include <string>

namespace aquaev {

/// Bad user input: a missing file, a malformed row, an invalid configuration value.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A configuration key that is unknown, ill-typed or out of range; the message names the key path.
class ConfigError : public InputError {
 public:
  using InputError::InputError;
};

}  // namespace aquaev
