#include "analysis/model_state.h"

#include <H5Cpp.h>

#include <algorithm>
#include <cstdio>

#include "common/error.h"
#include "common/memory.h"
#include "structure/structure_io.h"

namespace pbpm {

ModelState readStructureState(const std::string& path) {
  const Structure s = readStructure(path);
  ModelState m;
  m.position = s.position;
  m.radius = s.radius;
  m.porosity.assign(s.radius.size(), 0.0);
  m.pair = s.pair;
  m.bondRadius = s.bondRadius;
  m.restLength = s.bondLength0;
  m.active.assign(s.radius.size(), 1);
  m.intact.assign(s.bondRadius.size(), 1);
  m.voxelSize = s.voxelSize;
  return m;
}

namespace {
bool exists(const H5::H5File& f, const std::string& name) {
  std::string part;
  for (std::size_t p = 1; p <= name.size(); ++p)
    if (p == name.size() || name[p] == '/') {
      part = name.substr(0, p);
      if (H5Lexists(f.getId(), part.c_str(), H5P_DEFAULT) <= 0) return false;
    }
  return true;
}
template <class T>
std::vector<T> readAll(const H5::H5File& f, const std::string& name, const H5::PredType& type, std::size_t rows,
                       std::size_t cols, const std::string& path) {
  if (!exists(f, name))
    throw InputError(path + ": dataset " + name + " missing; expected a bpm-run results file (docs/results.md)");
  H5::DataSet d = f.openDataSet(name);
  H5::DataSpace sp = d.getSpace();
  hsize_t dims[2] = {0, 0};
  const int nd = sp.getSimpleExtentDims(dims);
  const std::size_t r = dims[0], c = nd > 1 ? dims[1] : 1;
  if ((rows && r != rows) || c != cols)
    throw InputError(path + ": dataset " + name + " has shape " + std::to_string(r) + " x " + std::to_string(c) +
                     "; expected " + std::to_string(rows) + " x " + std::to_string(cols));
  requireFitsInMemory(double(r) * double(c) * sizeof(T),
                      path + ": dataset " + name + " declares " + std::to_string(r) + " rows, which");
  std::vector<T> v(r * c);
  if (!v.empty()) d.read(v.data(), type);
  return v;
}
}  // namespace

ModelState readResultsState(const std::string& path, const std::string& snapshot) {
  H5::Exception::dontPrint();
  try {
    H5::H5File f(path, H5F_ACC_RDONLY);
    if (!exists(f, "/snapshots")) throw InputError(path + ": no /snapshots group; expected a bpm-run results file");
    H5::Group g = f.openGroup("/snapshots");
    std::vector<std::string> names;
    for (hsize_t k = 0; k < g.getNumObjs(); ++k) names.push_back(g.getObjnameByIdx(k));
    std::sort(names.begin(), names.end());
    if (names.empty()) throw InputError(path + ": /snapshots is empty");
    std::string pick;
    if (snapshot == "last") {
      pick = names.back();
    } else {
      char b[32];
      std::size_t used = 0;
      long n = -1;
      try {
        n = std::stol(snapshot, &used);
      } catch (...) {
      }
      if (n < 0 || used != snapshot.size())
        throw InputError("--snapshot '" + snapshot + "': expected 'last' or a snapshot number");
      std::snprintf(b, sizeof b, "%06ld", n);
      pick = b;
      if (!std::binary_search(names.begin(), names.end(), pick))
        throw InputError("--snapshot " + snapshot + ": " + path + " has snapshots " + names.front() + " .. " + names.back());
    }
    const std::string s = "/snapshots/" + pick;
    ModelState m;
    m.snapshot = pick;
    m.position = readAll<double>(f, s + "/particles/position", H5::PredType::NATIVE_DOUBLE, 0, 3, path);
    const std::size_t n = m.position.size() / 3;
    m.radius = readAll<double>(f, s + "/particles/radius", H5::PredType::NATIVE_DOUBLE, n, 1, path);
    m.porosity = exists(f, s + "/particles/porosity")
                     ? readAll<double>(f, s + "/particles/porosity", H5::PredType::NATIVE_DOUBLE, n, 1, path)
                     : std::vector<double>(n, 0.0);
    if (exists(f, s + "/particles/mass"))
      m.mass = readAll<double>(f, s + "/particles/mass", H5::PredType::NATIVE_DOUBLE, n, 1, path);
    m.pair = readAll<std::int64_t>(f, "/topology/bond_pair", H5::PredType::NATIVE_INT64, 0, 2, path);
    const std::size_t nb = m.pair.size() / 2;
    m.bondRadius = readAll<double>(f, s + "/bonds/radius", H5::PredType::NATIVE_DOUBLE, nb, 1, path);
    if (exists(f, s + "/bonds/rest_length"))  // slimmed files before session 11 do not have it
      m.restLength = readAll<double>(f, s + "/bonds/rest_length", H5::PredType::NATIVE_DOUBLE, nb, 1, path);
    m.active.assign(n, 1);
    if (exists(f, s + "/particles/flags")) {
      const std::vector<std::uint8_t> fl = readAll<std::uint8_t>(f, s + "/particles/flags", H5::PredType::NATIVE_UINT8, n, 1, path);
      for (std::size_t k = 0; k < n; ++k) m.active[k] = fl[k] & 1;
    }
    // bonds/broken is in every snapshot; bonds/status only where output.snapshot_fields keeps it
    const std::string bondState = exists(f, s + "/bonds/broken") ? s + "/bonds/broken" : s + "/bonds/status";
    const std::vector<std::uint8_t> st = readAll<std::uint8_t>(f, bondState, H5::PredType::NATIVE_UINT8, nb, 1, path);
    m.intact.resize(nb);
    for (std::size_t b = 0; b < nb; ++b) m.intact[b] = st[b] == 0;
    for (const std::int64_t p : m.pair)
      if (p < 0 || std::size_t(p) >= n) throw InputError(path + ": /topology/bond_pair names particle " + std::to_string(p) + " of " + std::to_string(n));
    if (exists(f, s + "/particles/moisture_mass") && exists(f, s + "/particles/biomass_mass") &&
        exists(f, s + "/particles/char_mass")) {
      m.speciesMass.assign(n, 0.0);
      for (const char* k : {"moisture_mass", "biomass_mass", "char_mass"}) {
        const std::vector<double> v = readAll<double>(f, s + "/particles/" + k, H5::PredType::NATIVE_DOUBLE, n, 1, path);
        for (std::size_t i = 0; i < n; ++i) m.speciesMass[i] += v[i];
      }
    }
    if (f.attrExists("scene")) {
      H5::Attribute a = f.openAttribute("scene");
      a.read(a.getStrType(), m.scene);
    }
    H5::Group sg = f.openGroup(s);
    if (sg.attrExists("time")) sg.openAttribute("time").read(H5::PredType::NATIVE_DOUBLE, &m.time);
    return m;
  } catch (const H5::Exception& e) {
    throw InputError(path + ": cannot read as a results file (" + e.getDetailMsg() + ")");
  }
}

std::vector<std::pair<std::string, std::vector<double>>> readHistory(const std::string& path,
                                                                     const std::vector<std::string>& names) {
  H5::Exception::dontPrint();
  std::vector<std::pair<std::string, std::vector<double>>> out;
  try {
    H5::H5File f(path, H5F_ACC_RDONLY);
    for (const std::string& n : names) {
      const std::string d = "/history/" + n;
      if (!exists(f, d)) continue;
      H5::DataSet ds = f.openDataSet(d);
      hsize_t len = 0;
      ds.getSpace().getSimpleExtentDims(&len);
      std::vector<double> v(len);
      if (len) ds.read(v.data(), H5::PredType::NATIVE_DOUBLE);
      out.emplace_back(n, std::move(v));
    }
  } catch (const H5::Exception& e) {
    throw InputError(path + ": cannot read /history (" + e.getDetailMsg() + ")");
  }
  return out;
}

}  // namespace pbpm
