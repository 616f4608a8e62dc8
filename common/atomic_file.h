#pragma once
// Outputs are written to a temporary name next to the target and renamed when complete
// (DESIGN.md, exit-code contract), so an interrupted or failed run leaves no half-written file.
#include <filesystem>
#include <string>
#include <string_view>

namespace pbpm {

class AtomicOutput {
public:
  explicit AtomicOutput(std::filesystem::path target);
  ~AtomicOutput();  // removes the temporary unless commit() was called
  const std::filesystem::path& tmp() const { return tmp_; }
  const std::filesystem::path& target() const { return target_; }
  // The whole content under tmp() with checked writes (commit() syncs it).
  void write(std::string_view bytes) const;
  // fsync(tmp) -- a file another library wrote is on the disk or the error shows here -- then
  // rename tmp -> target and fsync the folder. OutputError naming the target on any failure.
  void commit();

private:
  std::filesystem::path target_, tmp_;
  bool committed_ = false;
};

// An output folder made for a program's outputs: created (with its parents) if missing, and the
// folder itself removed again, when it was created here and is still empty, unless keep() was
// called (a failed run leaves no empty output folder behind; parents it created stay).
class OutputFolder {
public:
  explicit OutputFolder(std::filesystem::path dir);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  void keep() { keep_ = true; }

private:
  std::filesystem::path dir_;
  bool created_ = false, keep_ = false;
};

// AtomicOutput + write + commit: `text` is under `path` in full, or nothing is.
void writeFileAtomically(const std::filesystem::path& path, std::string_view text);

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
