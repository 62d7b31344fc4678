// Typed exceptions raised at hyperrl's boundaries (bad config, checkpoints, solver failures).
// The CLI catches hyperrl::Error and prints its message with a non-zero exit, never a stack trace.
#pragma once

#include <stdexcept>
#include <string>

namespace hyperrl {

/// Base of every error hyperrl reports to a user: the message is complete and printable as is.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A missing, truncated or corrupt checkpoint / weights file.
class CheckpointError : public Error {
 public:
  using Error::Error;
};

/// A numerical procedure (e.g. the trim solver) that could not produce a valid answer.
class SolverError : public Error {
 public:
  using Error::Error;
};

}  // namespace hyperrl
