#pragma once
// Outputs are written to a temporary name next to the target and renamed when complete
// (DESIGN.md, exit-code contract), so an interrupted or failed run leaves no half-written file.
#include <filesystem>
#include <string>

namespace pbpm {

class AtomicOutput {
public:
  explicit AtomicOutput(std::filesystem::path target);
  ~AtomicOutput();  // removes the temporary unless commit() was called
  const std::filesystem::path& tmp() const { return tmp_; }
  const std::filesystem::path& target() const { return target_; }
  void commit();  // renames tmp -> target

private:
  std::filesystem::path target_, tmp_;
  bool committed_ = false;
};

// Throws InputError naming `what` unless the parent folder of `p` exists and is writable, and `p`
// is either absent or a regular file that may be replaced: an existing file only when overwriting
// is allowed (the programs allow it with --force), a device, FIFO or folder never (as root, a
// rename over /dev/stdout would replace the device node).
void requireWritableParent(const std::filesystem::path& p, const std::string& what);

// Whether outputs may replace existing files. The library's default is yes (tests and embedding
// programs rerun into the same files); ct2bpm, bpm-run and porecompare set it from --force.
void setOverwriteExisting(bool allow);
bool overwriteExisting();

}  // namespace pbpm
