#pragma once
// The one error hierarchy (as libfranka's franka::Exception): every error cocarry throws on purpose is a
// cocarry::Error, and its subclass names the domain, which decides a command-line tool's exit status.
//   InputError    bad input: options, configuration and scenario files, CSV, logs          exit 2
//   ModelError    an invalid model (URDF robot model, Gaussian mixture): a kind of input   exit 2
//   BusError      the LCM bus cannot start or is misconfigured                              exit 1
//   LaunchError   a child process cannot be started or controlled                           exit 1
//   SessionError  a session of processes failed (a process died, never came up)            exit 1
// Anything else (std::exception from a library, an internal error) is exit 1.
#include <exception>
#include <stdexcept>

namespace cocarry {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class InputError : public Error {
 public:
  using Error::Error;
};

/// A model (robot URDF, GMM) that is missing, inconsistent or invalid. The message names the file or field.
class ModelError : public InputError {
 public:
  using InputError::InputError;
};

class BusError : public Error {
 public:
  using Error::Error;
};

class LaunchError : public Error {
 public:
  using Error::Error;
};

class SessionError : public Error {
 public:
  using Error::Error;
};

/// The exit statuses of cocarry's command-line tools (each tool's --help says which it uses).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,       // runtime failure: bus, launch, session, internal error
  kExitBadInput = 2,      // InputError (and ModelError): options, files, models
  kExitTargetMissed = 3,  // experiments: everything ran but a target was missed
};

/// kExitBadInput for an InputError (ModelError included), kExitFailure for anything else.
int exitCodeFor(const std::exception& e);

}  // namespace cocarry
