// The ITK-free half of CT volume input (ct_headers.h): text helpers, parseLength, the MetaImage
// and NRRD header scanners, slice lists of TIFF stacks, and the hand-written .mhd writer.
#include "imaging/ct_headers.h"

#include <zlib.h>


#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "imaging/ct_io.h"

namespace fs = std::filesystem;

namespace pbpm {
namespace ctio {

[[noreturn]] void fail(const std::string& where, const std::string& what) { throw InputError(where + ": " + what); }

std::string lower(std::string s) {
  for (auto& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  return b == std::string::npos ? std::string() : s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}
// Lower-case extension, with ".nii.gz" as one extension.
std::string extensionOf(const fs::path& p) {
  const std::string n = lower(p.filename().string());
  if (n.size() > 7 && n.ends_with(".nii.gz")) return ".nii.gz";
  return lower(p.extension().string());
}
std::string baseName(const fs::path& p) {  // file name without extensionOf()
  const std::string n = p.filename().string();
  return n.substr(0, n.size() - extensionOf(p).size());
}

// Metres per unit of a length unit name (as users, NRRD and ImageJ write them).
std::optional<double> unitMetres(const std::string& unit) {
  const std::string u = lower(trim(unit));
  if (u == "m" || u == "meter" || u == "metre") return 1.0;
  if (u == "cm") return 1e-2;
  if (u == "mm" || u == "millimeter" || u == "millimetre") return 1e-3;
  if (u == "um" || u == "\xc2\xb5m" || u == "\xce\xbcm" || u == "\\u00b5m" || u == "micron" || u == "microns" ||
      u == "micrometer" || u == "micrometre")
    return 1e-6;
  if (u == "nm") return 1e-9;
  return std::nullopt;
}

// ---- header inspection: does the header really carry a voxel size? --------------------------
namespace {
// The whole of `s` as an integer (a sign allowed), or nothing.
std::optional<long long> digits(const std::string& s) {
  long long v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}
}  // namespace

MetaHeader scanMetaHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot be opened");
  MetaHeader m;
  std::string line, data, ndims, dimSize, headerSize = "0";
  for (int n = 0; n < 1000 && data.empty() && std::getline(in, line); ++n) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = trim(line.substr(0, eq)), val = trim(line.substr(eq + 1));
    if (key == "ElementSpacing" || key == "ElementSize") m.hasSpacing = true;
    else if (key == "CompressedData") m.compressed = lower(val) == "true";
    else if (key == "HeaderSize") headerSize = val;
    else if (key == "NDims") ndims = val;
    else if (key == "DimSize") dimSize = val;
    else if (key == "BinaryDataByteOrderMSB" || key == "ElementByteOrderMSB") m.msb = lower(val) == "true";
    else if (key == "ElementDataFile") data = val;  // always the last header line
  }
  // What ITK's reader loops on (NDims = -3 never returns) or reads wrongly is refused here.
  long long nd = 0;
  if (!ndims.empty()) {
    const auto v = digits(ndims);
    if (!v || *v < 2 || *v > 4) fail(path, "MetaImage NDims = " + ndims + ": expected 2, 3 (or 4 with a single 4th index)");
    nd = *v;
  }
  if (!dimSize.empty() && nd > 0) {
    std::istringstream d(dimSize);
    long long count = 0;
    for (std::string tok; d >> tok; ++count)
      if (const auto v = digits(tok); !v || *v <= 0)
        fail(path, "MetaImage DimSize = " + dimSize + ": expected " + std::to_string(nd) + " positive integers");
    if (count != nd) fail(path, "MetaImage DimSize = " + dimSize + ": expected " + std::to_string(nd) + " positive integers");
  }
  const auto hsv = digits(headerSize);
  if (!hsv || *hsv < -1)
    fail(path, "MetaImage HeaderSize = " + headerSize + ": expected a byte count >= 0, or -1 (data at the end of the file)");
  const long long hs = *hsv;
  // A file list or a pattern ("slice%03d.raw 1 10 1") is left to ITK; a name may hold spaces.
  if (data.empty() || lower(data).rfind("list", 0) == 0 || data.find('%') != std::string::npos) return m;
  if (data == "LOCAL") {
    m.dataFile = path;
    m.dataOffset = std::uintmax_t(in.tellg()) + std::uintmax_t(std::max(hs, 0LL));
  } else {
    const fs::path f(data);
    m.dataFile = (f.is_absolute() ? f : fs::path(path).parent_path() / f).string();
    m.dataOffset = std::uintmax_t(std::max(hs, 0LL));
  }
  m.dataAtEnd = hs == -1;
  return m;
}

NrrdHeader scanNrrdHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot be opened");
  std::string line;
  if (!std::getline(in, line) || line.rfind("NRRD", 0) != 0)
    fail(path, "is not a NRRD file (it does not start with 'NRRD000x')");
  NrrdHeader h;
  bool raw = false, skip = false;
  std::string data;
  for (int n = 0; n < 10000 && std::getline(in, line); ++n) {
    if (trim(line).empty()) break;  // a blank line ends the header
    if (line[0] == '#' || line.find(":=") != std::string::npos) continue;
    const auto c = line.find(':');
    if (c == std::string::npos) continue;
    const std::string key = lower(trim(line.substr(0, c))), val = line.substr(c + 1);
    if (key == "spacings" || key == "space directions") h.hasSpacing = true;
    if (key == "spacings") {
      std::istringstream in(val);
      for (std::string tok; in >> tok;) {
        double v = 0;
        const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
        if (r.ec != std::errc() || r.ptr != tok.data() + tok.size() || !std::isfinite(v) || v <= 0) h.badSpacing = trim(val);
      }
    }
    if (key == "encoding") raw = lower(trim(val)) == "raw";
    if (key == "byte skip" || key == "line skip") skip = true;
    if (key == "data file" || key == "datafile") data = trim(val);
    if (key != "space units" && key != "units") continue;
    static const std::regex quoted("\"([^\"]*)\"");
    std::optional<double> unit;
    for (std::sregex_iterator it(val.begin(), val.end(), quoted), end; it != end; ++it) {
      const std::string u = (*it)[1];
      if (trim(u).empty()) continue;
      const auto m = unitMetres(u);
      if (!m || (unit && *unit != *m))
        fail(path, "NRRD " + key + " '" + trim(val) + "' is not supported; expected one length unit such as \"mm\" or \"um\"");
      unit = m;
    }
    if (unit) h.unitM = *unit;
  }
  if (!raw || skip || data.find_first_of("% ") != std::string::npos || lower(data).rfind("list", 0) == 0) return h;
  if (data.empty()) {
    h.dataFile = path;
    h.dataOffset = std::uintmax_t(in.tellg());
  } else {
    h.dataFile = (fs::path(data).is_absolute() ? fs::path(data) : fs::path(path).parent_path() / data).string();
  }
  return h;
}

// ---- slice lists ----------------------------------------------------------------------------
// TIFF files of a folder sorted by the last number in their names, optionally cut to
// [first, last]; the numbers must be consecutive (a gap means a lost slice).
std::vector<std::string> folderSlices(const std::string& dir, int first, int last) {
  std::vector<std::pair<long long, std::string>> s;
  std::string unnumbered;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string(), ext = extensionOf(e.path());
    if (!e.is_regular_file() || name[0] == '.' || (ext != ".tif" && ext != ".tiff")) continue;
    static const std::regex lastNumber("([0-9]+)[^0-9]*$");
    const std::string stem = baseName(e.path());
    std::smatch m;
    const auto n = std::regex_search(stem, m, lastNumber) ? digits(m[1]) : std::nullopt;
    if (!n) unnumbered = e.path().string();
    else s.emplace_back(*n, e.path().string());
  }
  if (s.empty() && unnumbered.empty()) fail(dir, "folder holds no .tif/.tiff files; expected one TIFF file per slice");
  if (s.empty()) return {unnumbered};  // one file (may be a multi-page TIFF)
  if (!unnumbered.empty()) fail(unnumbered, "has no slice number in its name; expected names like slice_0001.tif in " + dir);
  std::sort(s.begin(), s.end());
  std::vector<std::string> out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (i > 0 && s[i].first == s[i - 1].first)
      fail(dir, "'" + s[i - 1].second + "' and '" + s[i].second + "' have the same slice number " + std::to_string(s[i].first));
    if ((first >= 0 && s[i].first < first) || (last >= 0 && s[i].first > last)) continue;
    if (!out.empty() && s[i].first != s[i - 1].first + 1)
      fail(dir, "slice numbers jump from " + std::to_string(s[i - 1].first) + " to " + std::to_string(s[i].first) +
                    " ('" + s[i].second + "'); expected consecutive slices (missing files?)");
    out.push_back(s[i].second);
  }
  if (out.empty()) fail(dir, "no slice numbered " + std::to_string(first) + " to " + std::to_string(last) + " in the folder");
  return out;
}

// Files named by a printf pattern with one %d, %Nd or %0Nd; missing numbers in the range are
// an error. Without first/last, the range is the contiguous run from the lowest number present.
std::vector<std::string> patternSlices(const std::string& pattern, int first, int last) {
  const fs::path p(pattern);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const std::string fname = p.filename().string();
  static const std::regex conv("^([^%]*)%(0?)([0-9]*)d([^%]*)$");
  std::smatch m;
  if (dir.string().find('%') != std::string::npos || !std::regex_match(fname, m, conv))
    fail(pattern, "is not a slice pattern; expected one %d, %Nd or %0Nd in the file name, e.g. scan/slice_%04d.tif");
  const std::string prefix = m[1], suffix = m[4];
  const bool zero = m[2].length() > 0;
  const std::size_t width = m[3].length() ? std::size_t(std::stoul(m[3])) : 0;
  auto name = [&](long long n) {
    std::string num = std::to_string(n);
    if (num.size() < width) num.insert(0, width - num.size(), zero ? '0' : ' ');
    return prefix + num + suffix;
  };
  if (!fs::is_directory(dir)) fail(pattern, "folder '" + dir.string() + "' does not exist");
  std::vector<long long> present;
  if (first < 0 || last < 0) {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string f = e.path().filename().string();
      if (f.size() <= prefix.size() + suffix.size() || !f.starts_with(prefix) || !f.ends_with(suffix)) continue;
      const auto n = digits(trim(f.substr(prefix.size(), f.size() - prefix.size() - suffix.size())));
      if (n && name(*n) == f) present.push_back(*n);
    }
    std::sort(present.begin(), present.end());
    if (present.empty()) fail(pattern, "no file in '" + dir.string() + "' matches the pattern (e.g. '" + name(first < 0 ? 0 : first) + "')");
    if (first < 0) first = int(present.front());
    if (last < 0) {
      last = first;
      while (std::binary_search(present.begin(), present.end(), last + 1LL)) ++last;
      if (present.back() > last)
        fail(pattern, "slices " + std::to_string(first) + " to " + std::to_string(last) + " are present, then '" + name(last + 1) +
                          "' is missing although '" + name(present.back()) + "' exists; give the first/last slice to choose a range");
    }
  }
  if (last < first) fail(pattern, "slice range " + std::to_string(first) + " to " + std::to_string(last) + " is empty");
  std::vector<std::string> out, missing;
  for (long long n = first; n <= last; ++n) {
    out.push_back((dir / name(n)).string());
    if (!fs::is_regular_file(out.back())) missing.push_back(name(n));
  }
  if (!missing.empty()) {
    std::string list;
    for (std::size_t i = 0; i < missing.size() && i < 5; ++i) list += (i ? ", '" : "'") + missing[i] + "'";
    fail(pattern, std::to_string(missing.size()) + " of the slices " + std::to_string(first) + " to " + std::to_string(last) +
                      " are missing (" + list + (missing.size() > 5 ? ", ..." : "") + "); expected every slice of the range");
  }
  return out;
}

Inflated inflateFile(const std::string& file, std::uintmax_t offset, void* dst, std::size_t need, bool toEnd) {
  Inflated r;
  std::ifstream in(file, std::ios::binary);
  in.seekg(std::streamoff(offset));
  z_stream z{};
  if (!in || inflateInit2(&z, 15 + 32) != Z_OK) return r;  // 15 + 32: zlib or gzip, by its header
  std::vector<unsigned char> buf(1 << 20), sink;
  int rc = Z_OK;
  while (rc == Z_OK && (r.bytes < need || toEnd)) {
    if (z.avail_in == 0) {
      in.read(reinterpret_cast<char*>(buf.data()), std::streamsize(buf.size()));
      z.avail_in = unsigned(in.gcount());
      z.next_in = buf.data();
      if (z.avail_in == 0) break;
    }
    if (r.bytes < need) {  // into dst
      z.next_out = static_cast<unsigned char*>(dst) + r.bytes;
      z.avail_out = unsigned(std::min<std::uintmax_t>(need - r.bytes, 1u << 30));
    } else {  // past what dst takes: counted only
      sink.resize(1 << 20);
      z.next_out = sink.data();
      z.avail_out = unsigned(sink.size());
    }
    const unsigned before = z.avail_out;
    rc = inflate(&z, Z_NO_FLUSH);
    r.bytes += before - z.avail_out;
  }
  r.complete = rc == Z_STREAM_END;
  inflateEnd(&z);
  return r;
}

// MetaImage with a separate .raw written by hand: ITK's writer would name the data file after
// the temporary header name, which the final rename would break.
void writeMhd(const AnyVolume& v, const fs::path& target) {
  static const char* met[] = {"MET_UCHAR", "MET_USHORT", "MET_SHORT", "MET_FLOAT"};
  const GridGeometry& g = geometryOf(v);
  const fs::path rawTarget = target.parent_path() / (baseName(target) + ".raw");
  AtomicOutput raw(rawTarget), hdr(target);
  std::visit([&](const auto& x) {
    raw.write({reinterpret_cast<const char*>(x.data.data()), x.data.size() * sizeof(x.data[0])});
  }, v);
  std::ostringstream o;
  o.precision(17);
  o << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = "
    << (std::endian::native == std::endian::big ? "True" : "False")
    << "\nCompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = " << g.origin[0] * 1e3 << ' '
    << g.origin[1] * 1e3 << ' ' << g.origin[2] * 1e3 << "\nElementSpacing = " << g.voxel_size * 1e3 << ' '
    << g.voxel_size * 1e3 << ' ' << g.voxel_size * 1e3 << "\nDimSize = " << g.dims[0] << ' ' << g.dims[1] << ' '
    << g.dims[2] << "\nElementType = " << met[v.index()] << "\nElementDataFile = " << rawTarget.filename().string() << "\n";
  hdr.write(o.str());
  raw.commit();
  hdr.commit();
}

}  // namespace ctio

// ---- public API -----------------------------------------------------------------------------
double parseLength(const std::string& s, const std::string& what) {
  using namespace ctio;
  const std::string t = trim(s), where = what + " '" + s + "'";
  const char* b = t.data() + (!t.empty() && t[0] == '+');
  const char* e = t.data() + t.size();
  double v = 0;
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || t.empty())
    throw InputError(where + " is not a number with an optional unit; expected e.g. 12um, 0.012mm or 12e-6");
  const std::string unit = trim(std::string(ptr, e));
  const auto m = unit.empty() ? std::optional<double>(1.0) : unitMetres(unit);
  if (!m) throw InputError(where + " has an unknown unit '" + unit + "'; expected m, cm, mm, um (µm, micron) or nm");
  const double r = v * *m;
  if (!std::isfinite(r) || r <= 0) throw InputError(where + " is not a finite length > 0");
  return r;
}

}  // namespace pbpm
