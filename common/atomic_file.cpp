#include "common/atomic_file.h"

#include <unistd.h>

#include <system_error>

#include "common/error.h"

namespace pbpm {

AtomicOutput::AtomicOutput(std::filesystem::path target) : target_(std::move(target)) {
  tmp_ = target_;
  tmp_ += ".tmp-" + std::to_string(::getpid());
  // keep the extension last: some writers (ITK, OpenVDB) pick the format from it
  tmp_ = target_.parent_path() /
         (target_.stem().string() + ".tmp-" + std::to_string(::getpid()) + target_.extension().string());
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void AtomicOutput::commit() {
  std::filesystem::rename(tmp_, target_);
  committed_ = true;
}

namespace {
bool gOverwrite = true;
}

void setOverwriteExisting(bool allow) { gOverwrite = allow; }
bool overwriteExisting() { return gOverwrite; }

void requireWritableParent(const std::filesystem::path& p, const std::string& what) {
  std::error_code ec;
  const auto st = std::filesystem::symlink_status(p, ec);
  if (!ec && std::filesystem::exists(st)) {
    if (!std::filesystem::is_regular_file(st))
      throw InputError(what + " '" + p.string() + "': exists and is not a regular file (a folder, link, device or FIFO); "
                       "expected a new file name or a file to replace");
    if (!gOverwrite)
      throw InputError(what + " '" + p.string() + "': exists; pass --force to replace it");
  }
  auto parent = p.parent_path();
  if (parent.empty()) parent = ".";
  if (!std::filesystem::is_directory(parent))
    throw InputError(what + " '" + p.string() + "': folder '" + parent.string() + "' does not exist");
  if (::access(parent.c_str(), W_OK) != 0)
    throw InputError(what + " '" + p.string() + "': folder '" + parent.string() + "' is not writable");
}

}  // namespace pbpm
