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
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
    << "    <Grid Name=\"run\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const SnapshotInfo& s : snaps) {
    char base[32];
    std::snprintf(base, sizeof base, "/snapshots/%06zu", s.index);
    const std::string g = base;
    o << "    <Grid Name=\"snapshot " << s.index << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "      <Time Value=\"" << num(s.time) << "\"/>\n"
      << "      <Grid Name=\"particles\" GridType=\"Uniform\">\n"
      << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N << "\" NodesPerElement=\"1\">\n";
    item(o, h5, "/topology/polyvertex", N, "Int", 8);
    o << "        </Topology>\n        <Geometry GeometryType=\"XYZ\">\n";
    item(o, h5, g + "/particles/position", N + " 3", "Float", 8);
    o << "        </Geometry>\n";
    attribute(o, h5, "radius", "Scalar", "Node", g + "/particles/radius", N);
    if (s.mechanics) {
      attribute(o, h5, "velocity", "Vector", "Node", g + "/particles/velocity", N + " 3");
      attribute(o, h5, "angular_velocity", "Vector", "Node", g + "/particles/angular_velocity", N + " 3");
      attribute(o, h5, "force", "Vector", "Node", g + "/particles/force", N + " 3");
    }
    attribute(o, h5, "flags", "Scalar", "Node", g + "/particles/flags", N, "UChar", 1);
    for (const std::string& f : s.particleFields)
      attribute(o, h5, xmlEscape(f).c_str(), "Scalar", "Node", g + "/particles/" + xmlEscape(f), N);
    o << "      </Grid>\n";
    if (m > 0) {  // an empty Polyline topology makes readers fail
      o << "      <Grid Name=\"bonds\" GridType=\"Uniform\">\n"
        << "        <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << M << "\" NodesPerElement=\"2\">\n";
      item(o, h5, "/topology/bond_pair", M + " 2", "Int", 8);
      o << "        </Topology>\n        <Geometry GeometryType=\"XYZ\">\n";
      item(o, h5, g + "/particles/position", N + " 3", "Float", 8);
      o << "        </Geometry>\n";
      attribute(o, h5, "bond_radius", "Scalar", "Cell", g + "/bonds/radius", M);
      attribute(o, h5, "broken", "Scalar", "Cell", g + "/bonds/broken", M, "UChar", 1);
      if (s.mechanics) {
        attribute(o, h5, "rest_length", "Scalar", "Cell", g + "/bonds/rest_length", M);
        attribute(o, h5, "shear_force", "Vector", "Cell", g + "/bonds/shear_force", M + " 3");
        attribute(o, h5, "bending_moment", "Vector", "Cell", g + "/bonds/bending_moment", M + " 3");
        attribute(o, h5, "torsion_moment", "Scalar", "Cell", g + "/bonds/torsion_moment", M);
      }
      for (const std::string& f : s.bondFields)
        attribute(o, h5, xmlEscape(f).c_str(), "Scalar", "Cell", g + "/bonds/" + xmlEscape(f), M);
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
