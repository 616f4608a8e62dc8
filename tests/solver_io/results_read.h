#pragma once
// Minimal HDF5 reading for the tests: what a researcher's script would read from results.h5.
#include <hdf5.h>

#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace pbpm::test {

class H5File {
public:
  explicit H5File(const std::string& path) : id_(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {
    if (id_ < 0) throw std::runtime_error("cannot open " + path);
  }
  ~H5File() { H5Fclose(id_); }
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;

  // Any numeric dataset, converted to double, flattened row-major.
  std::vector<double> read(const std::string& path) const {
    const hid_t d = H5Dopen2(id_, path.c_str(), H5P_DEFAULT);
    if (d < 0) throw std::runtime_error("no dataset " + path);
    const hid_t s = H5Dget_space(d);
    std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
    if (!v.empty()) H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(s);
    H5Dclose(d);
    return v;
  }
  double attr(const std::string& obj, const char* name) const {
    const hid_t o = H5Oopen(id_, obj.c_str(), H5P_DEFAULT);
    const hid_t a = H5Aopen(o, name, H5P_DEFAULT);
    double v = 0;
    if (a < 0 || H5Aread(a, H5T_NATIVE_DOUBLE, &v) < 0) throw std::runtime_error("no attribute " + obj + " " + name);
    H5Aclose(a);
    H5Oclose(o);
    return v;
  }
  std::string stringAttr(const std::string& obj, const char* name) const {
    const hid_t o = H5Oopen(id_, obj.c_str(), H5P_DEFAULT);
    const hid_t a = H5Aopen(o, name, H5P_DEFAULT);
    if (a < 0) throw std::runtime_error("no attribute " + obj + " " + name);
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    char* p = nullptr;
    H5Aread(a, t, &p);
    std::string out = p ? p : "";
    H5free_memory(p);
    H5Tclose(t);
    H5Aclose(a);
    H5Oclose(o);
    return out;
  }
  std::size_t snapshots() const {
    const hid_t g = H5Gopen2(id_, "/snapshots", H5P_DEFAULT);
    H5G_info_t info;
    H5Gget_info(g, &info);
    H5Gclose(g);
    return info.nlinks;
  }
  static std::string snapshot(std::size_t k) {
    char b[32];
    std::snprintf(b, sizeof b, "/snapshots/%06zu", k);
    return b;
  }
  std::string lastSnapshot() const { return snapshot(snapshots() - 1); }

private:
  hid_t id_;
};

}  // namespace pbpm::test
