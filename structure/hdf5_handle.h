#pragma once
// HDF5 C-API plumbing shared by the structure file (structure/structure_io.cpp) and the results
// file (solver/io/results_h5.cpp): an RAII id and the text of the innermost HDF5 error. The C API
// is used (not the C++ one) because group and file creation properties (track times off) are only
// reachable through it.
#include <hdf5.h>

#include <string>
#include <utility>

namespace pbpm::h5 {

class Hid {
public:
  Hid() = default;
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Hid(Hid&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), close_(o.close_) {}
  Hid& operator=(Hid&& o) noexcept {
    std::swap(id_, o.id_);
    std::swap(close_, o.close_);
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() {
    if (id_ >= 0 && close_) close_(id_);
  }
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  herr_t close() {  // explicit close to see a failed flush (disk full) as an error
    const herr_t r = id_ >= 0 && close_ ? close_(id_) : 0;
    id_ = H5I_INVALID_HID;
    return r;
  }

private:
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

// Errors are reported through hdf5Error(), not printed by HDF5's automatic handler. (A file whose
// close failed on a full disk stays in HDF5's table and crashes its exit handler: the programs
// leave without exit handlers after an OutputError, app::runProgram.)
inline void silenceHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// The description of the innermost error on HDF5's default stack (then cleared).
inline std::string hdf5Error() {
  std::string text;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* out) -> herr_t {
        if (n == 0 && e->desc) *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &text);
  H5Eclear2(H5E_DEFAULT);
  // A failed write(2) reads "file write failed: time = ..., errno = 28, error message = 'No space
  // left on device', ...": the system's reason is the part worth showing.
  const std::string key = "error message = '";
  if (const auto a = text.find(key); a != std::string::npos)
    if (const auto b = text.find('\'', a + key.size()); b != std::string::npos)
      return text.substr(a + key.size(), b - a - key.size());
  return text.empty() ? "unknown HDF5 error" : text;
}

}  // namespace pbpm::h5
