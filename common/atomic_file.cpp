#include "common/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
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

namespace {

[[noreturn]] void failWrite(const std::string& shownAs, const std::string& what, int err) {
  throw OutputError(shownAs + ": cannot " + what + " (" + std::strerror(err) + ")");
}

// Closes fd; the close of a file on NFS may report a deferred write error.
void closeChecked(int fd, const std::string& shownAs) {
  if (::close(fd) != 0 && errno != EINTR) failWrite(shownAs, "close the file", errno);
}

// `bytes` into `path` (created or truncated) with checked write(2) calls; any failure (disk full:
// ENOSPC, EDQUOT, EIO) is an OutputError naming `shownAs` and the reason. The fsync is commit()'s.
void writeFileChecked(const std::filesystem::path& path, std::string_view bytes, const std::string& shownAs) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) failWrite(shownAs, "create '" + path.string() + "'", errno);
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, std::min<std::size_t>(left, std::size_t(1) << 30));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : ENOSPC;
      ::close(fd);
      failWrite(shownAs, "write " + std::to_string(bytes.size()) + " bytes", err);
    }
    p += n;
    left -= std::size_t(n);
  }
  closeChecked(fd, shownAs);
}

// fsync of an existing file (OutputError naming `shownAs`): a file another library wrote is on the
// disk, or its write error shows here.
void syncFile(const std::filesystem::path& path, const std::string& shownAs) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) failWrite(shownAs, "open '" + path.string() + "' to sync it", errno);
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    failWrite(shownAs, "write the file to the disk (fsync)", err);
  }
  closeChecked(fd, shownAs);
}

}  // namespace

void AtomicOutput::write(std::string_view bytes) const { writeFileChecked(tmp_, bytes, target_.string()); }

void AtomicOutput::commit() {
  syncFile(tmp_, target_.string());
  std::error_code ec;
  std::filesystem::rename(tmp_, target_, ec);
  if (ec) throw OutputError(target_.string() + ": cannot rename the completed '" + tmp_.string() + "' to it (" + ec.message() + ")");
  committed_ = true;
  // The rename itself is durable once the folder is synced (a crash after commit() keeps the file).
  auto dir = target_.parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);  // folders on some filesystems refuse fsync (EINVAL): the file is synced already
    ::close(fd);
  }
}

OutputFolder::OutputFolder(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  if (std::filesystem::exists(dir_, ec)) return;
  if (!std::filesystem::create_directories(dir_, ec) && ec)
    throw OutputError(dir_.string() + ": cannot create the output folder (" + ec.message() + ")");
  created_ = true;
}

OutputFolder::~OutputFolder() {
  if (!created_ || keep_) return;
  std::error_code ec;
  if (std::filesystem::is_empty(dir_, ec) && !ec) std::filesystem::remove(dir_, ec);
}

void writeFileAtomically(const std::filesystem::path& path, std::string_view text) {
  AtomicOutput out(path);
  out.write(text);
  out.commit();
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
