#pragma once
// The fuzz targets whose readers take a path: the input bytes in a temporary file, removed when the
// InputFile goes out of scope.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace pbpm::fuzz {

class InputFile {
public:
  InputFile(const std::uint8_t* data, std::size_t size, const std::string& ext)
      : path_("/tmp/pbpm-fuzz-" + std::to_string(getpid()) + ext) {
    if (FILE* f = std::fopen(path_.c_str(), "wb")) {
      std::fwrite(data, 1, size, f);
      std::fclose(f);
    }
  }
  ~InputFile() { std::remove(path_.c_str()); }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  const std::string& path() const { return path_; }

private:
  std::string path_;
};

}  // namespace pbpm::fuzz
