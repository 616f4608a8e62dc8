#pragma once
// Error types shared by all PelletBPM programs.
//
// InputError means the user gave us something we cannot use (missing file, wrong dimensions, missing
// voxel size, NaN parameter): the programs print its message and exit with code 2. Every message
// names the file (or option), the field and what was expected. Anything else that escapes is an
// internal failure (exit code 1).
#include <stdexcept>
#include <string>

namespace pbpm {

class InputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// An output that cannot be written (disk full, quota, a read-only folder, an I/O error): also exit
// code 2, the message names the path and the system's reason; nothing is left under the final name.
class OutputError : public InputError {
public:
  using InputError::InputError;
};

// Exit codes of the DESIGN.md contract.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInternal = 1;
inline constexpr int kExitBadInput = 2;

// Throws InputError("<where>: <field> is <value>; expected <expected>") unless ok.
inline void require(bool ok, const std::string& where, const std::string& what) {
  if (!ok) throw InputError(where + ": " + what);
}

}  // namespace pbpm
