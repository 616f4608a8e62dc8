#include "structure/xdmf.h"

#include <sstream>

namespace pbpm {
namespace {

// One heavy-data item: `h5:/dataset` with its dimensions and number type.
void dataItem(std::ostream& o, const std::string& indent, const std::string& h5,
              const char* dataset, const std::string& dims, const char* numberType) {
  o << indent << "<DataItem Dimensions=\"" << dims << "\" NumberType=\"" << numberType
    << "\" Precision=\"8\" Format=\"HDF\">" << h5 << ':' << dataset << "</DataItem>\n";
}

void attribute(std::ostream& o, const std::string& h5, const char* name, const char* center,
               const char* dataset, std::size_t count) {
  o << "        <Attribute Name=\"" << name << "\" AttributeType=\"Scalar\" Center=\"" << center
    << "\">\n";
  dataItem(o, "          ", h5, dataset, std::to_string(count), "Float");
  o << "        </Attribute>\n";
}

}  // namespace

std::string xmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string structureXdmf(const Structure& s, const std::string& h5FileName) {
  const std::string h5 = xmlEscape(h5FileName);
  const std::size_t n = s.particleCount(), m = s.bondCount();
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    << "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
    << "  <Domain>\n"
    << "    <Grid Name=\"structure\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
    << "      <Grid Name=\"particles\" GridType=\"Uniform\">\n"
    << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
    << "\" NodesPerElement=\"1\">\n";
  dataItem(o, "          ", h5, "/xdmf/polyvertex", std::to_string(n), "Int");
  o << "        </Topology>\n"
    << "        <Geometry GeometryType=\"XYZ\">\n";
  dataItem(o, "          ", h5, "/particles/position", std::to_string(n) + " 3", "Float");
  o << "        </Geometry>\n";
  attribute(o, h5, "radius", "Node", "/particles/radius", n);
  if (!s.externalArea.empty())
    attribute(o, h5, "external_area", "Node", "/particles/external_area", n);
  o << "      </Grid>\n";
  // An empty Polyline topology makes readers fail on a 0 x 2 dataset: no bonds, no bonds grid.
  if (m > 0) {
    o << "      <Grid Name=\"bonds\" GridType=\"Uniform\">\n"
      << "        <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << m
      << "\" NodesPerElement=\"2\">\n";
    dataItem(o, "          ", h5, "/bonds/pair", std::to_string(m) + " 2", "Int");
    o << "        </Topology>\n"
      // XDMF 3 shares an element by XInclude/XPointer; the XDMF library resolves it to the same
      // in-memory Geometry (not a second read). xpointer must be the element's only attribute.
      << "        <xi:include "
         "xpointer=\"xpointer(/Xdmf/Domain/Grid/Grid[@Name='particles']/Geometry)\"/>\n";
    attribute(o, h5, "bond_radius", "Cell", "/bonds/radius", m);
    attribute(o, h5, "length0", "Cell", "/bonds/length0", m);
    o << "      </Grid>\n";
  }
  o << "    </Grid>\n"
    << "  </Domain>\n"
    << "</Xdmf>\n";
  return o.str();
}

}  // namespace pbpm
