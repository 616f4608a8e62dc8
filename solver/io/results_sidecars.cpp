#include "solver/io/results_h5.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "structure/xdmf.h"

// The text sidecars of results.h5: the .xdmf that ParaView opens and history.csv.
namespace pbpm {

namespace {

void item(std::ostream& o, const std::string& h5, const std::string& path, const std::string& dims, const char* type,
          int precision) {
  o << "          <DataItem Dimensions=\"" << dims << "\" NumberType=\"" << type << "\" Precision=\"" << precision
    << "\" Format=\"HDF\">" << h5 << ':' << path << "</DataItem>\n";
}

void attribute(std::ostream& o, const std::string& h5, const char* name, const char* kind, const char* center,
               const std::string& path, const std::string& dims, const char* type = "Float", int precision = 8) {
  o << "        <Attribute Name=\"" << name << "\" AttributeType=\"" << kind << "\" Center=\"" << center << "\">\n";
  item(o, h5, path, dims, type, precision);
  o << "        </Attribute>\n";
}

std::string num(double v) {
  char buf[40];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

std::string resultsXdmf(const std::vector<SnapshotInfo>& snaps, std::size_t n, std::size_t m, const std::string& file) {
  const std::string h5 = xmlEscape(file), N = std::to_string(n), M = std::to_string(m);
  // Every dataset of the snapshot as an attribute, typed as stored (float32 snapshots: Precision 4).
  const auto fieldAttr = [&](std::ostringstream& o, const SnapshotField& f, const std::string& name, const char* center,
                             const std::string& path, const std::string& rows) {
    const char* type = f.integer ? (f.bytes == 1 ? "UChar" : "Int") : "Float";
    attribute(o, h5, xmlEscape(name).c_str(), f.cols == 3 ? "Vector" : "Scalar", center, path + "/" + xmlEscape(f.name),
              f.cols == 3 ? rows + " 3" : rows, type, f.bytes);
  };
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
    << "    <Grid Name=\"run\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const SnapshotInfo& s : snaps) {
    char base[32];
    std::snprintf(base, sizeof base, "/snapshots/%06zu", s.index);
    const std::string g = base;
    int positionBytes = 8;
    for (const SnapshotField& f : s.particle)
      if (f.name == "position") positionBytes = f.bytes;
    o << "    <Grid Name=\"snapshot " << s.index << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "      <Time Value=\"" << num(s.time) << "\"/>\n"
      << "      <Grid Name=\"particles\" GridType=\"Uniform\">\n"
      << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N << "\" NodesPerElement=\"1\">\n";
    item(o, h5, "/topology/polyvertex", N, "Int", 8);
    o << "        </Topology>\n        <Geometry GeometryType=\"XYZ\">\n";
    item(o, h5, g + "/particles/position", N + " 3", "Float", positionBytes);
    o << "        </Geometry>\n";
    for (const SnapshotField& f : s.particle)
      if (f.name != "position") fieldAttr(o, f, f.name, "Node", g + "/particles", N);
    o << "      </Grid>\n";
    if (m > 0) {  // an empty Polyline topology makes readers fail
      o << "      <Grid Name=\"bonds\" GridType=\"Uniform\">\n"
        << "        <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << M << "\" NodesPerElement=\"2\">\n";
      item(o, h5, "/topology/bond_pair", M + " 2", "Int", 8);
      o << "        </Topology>\n        <Geometry GeometryType=\"XYZ\">\n";
      item(o, h5, g + "/particles/position", N + " 3", "Float", positionBytes);
      o << "        </Geometry>\n";
      for (const SnapshotField& f : s.bond)  // "radius" is shown as bond_radius (the particles have one too)
        fieldAttr(o, f, f.name == "radius" ? "bond_radius" : f.name, "Cell", g + "/bonds", M);
      o << "      </Grid>\n";
    }
    o << "    </Grid>\n";
  }
  o << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return o.str();
}

std::string historyCsv(const HistoryTable& h) {
  std::string out;
  for (std::size_t c = 0; c < h.names.size(); ++c)
    out += (c ? "," : "") + h.names[c] + " [" + h.units[c] + "]";
  out += "\n";
  char buf[40];
  for (std::size_t r = 0; r < h.rows(); ++r) {
    for (std::size_t c = 0; c < h.names.size(); ++c) {
      if (c) out += ",";
      const double v = h.columns[c][r];
      if (h.integer[c]) out += std::to_string(static_cast<std::uint64_t>(v));
      else if (std::isnan(v)) out += "nan";
      else out.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
    }
    out += "\n";
  }
  return out;
}

}  // namespace pbpm
