// What a reader of trajectory.xdmf relies on, checked without the writer's code: the file is
// well-formed XML (a small strict parser: prolog, comments, elements, quoted attributes,
// entities; nothing after the root), an XDMF 3 temporal collection whose grids are the frames
// 000000, 000001, ... in order, each a Uniform particle grid or (with mesh walls) a spatial
// collection of the particle grid and Triangle grids, and every DataItem names a dataset of the
// HDF5 file beside it, in the frame's group or in /walls, with the dimensions it states.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace tumbler::test {

struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attrs;
  std::vector<XmlElement> children;
  std::string text;  // character data directly inside, entities decoded
};

namespace detail {

class XmlParser {
 public:
  explicit XmlParser(const std::string& s) : s_(s) {}

  // The document's root element; throws std::runtime_error naming the byte offset on any
  // well-formedness error.
  XmlElement document() {
    if (s_.compare(0, 5, "<?xml") == 0) {
      const std::size_t e = s_.find("?>");
      if (e == std::string::npos) fail("unterminated XML declaration");
      i_ = e + 2;
    }
    misc();
    if (!at('<')) fail("no root element");
    XmlElement root = element();
    misc();
    if (i_ != s_.size()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error("XML: " + why + " at byte " + std::to_string(i_) + " of " + std::to_string(s_.size()));
  }
  bool at(char c) const { return i_ < s_.size() && s_[i_] == c; }
  bool starts(const char* p) const { return s_.compare(i_, std::char_traits<char>::length(p), p) == 0; }
  void space() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void comment() {
    const std::size_t e = s_.find("-->", i_ + 4);
    if (e == std::string::npos) fail("unterminated comment");
    i_ = e + 3;
  }
  // Whitespace and comments (outside the root element).
  void misc() {
    for (space(); starts("<!--"); space()) comment();
  }
  std::string name() {
    const std::size_t b = i_;
    while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_' || s_[i_] == ':' ||
                              s_[i_] == '-' || s_[i_] == '.'))
      ++i_;
    if (i_ == b || std::isdigit(static_cast<unsigned char>(s_[b]))) fail("bad name");
    return s_.substr(b, i_ - b);
  }
  // Character data up to `end` (exclusive), entities decoded; '<' is an error.
  std::string chars(std::size_t end) {
    std::string out;
    while (i_ < end) {
      const char c = s_[i_];
      if (c == '<') fail("'<' in character data");
      if (c != '&') {
        out += c;
        ++i_;
        continue;
      }
      static const std::pair<const char*, char> entities[] = {
          {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
      bool known = false;
      for (const auto& [e, ch] : entities)
        if (starts(e)) {
          out += ch;
          i_ += std::char_traits<char>::length(e);
          known = true;
          break;
        }
      if (!known) fail("unknown entity");
    }
    return out;
  }
  XmlElement element() {
    ++i_;  // '<'
    XmlElement el;
    el.name = name();
    for (;;) {
      const std::size_t before = i_;
      space();
      if (starts("/>")) {
        i_ += 2;
        return el;
      }
      if (at('>')) {
        ++i_;
        break;
      }
      if (i_ == before) fail("no space before an attribute");
      const std::string key = name();
      space();
      if (!at('=')) fail("attribute without '='");
      ++i_;
      space();
      if (!at('"') && !at('\'')) fail("unquoted attribute value");
      const char q = s_[i_++];
      const std::size_t e = s_.find(q, i_);
      if (e == std::string::npos) fail("unterminated attribute value");
      std::string value = chars(e);
      ++i_;
      if (!el.attrs.emplace(key, value).second) fail("repeated attribute " + key);
    }
    for (;;) {
      const std::size_t lt = s_.find('<', i_);
      if (lt == std::string::npos) fail("element " + el.name + " is not closed");
      el.text += chars(lt);
      if (starts("<!--")) {
        comment();
      } else if (starts("</")) {
        i_ += 2;
        if (name() != el.name) fail("closing tag does not match <" + el.name + ">");
        space();
        if (!at('>')) fail("bad closing tag");
        ++i_;
        return el;
      } else {
        el.children.push_back(element());
      }
    }
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

inline std::string slurp_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::vector<std::string> split(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

}  // namespace detail

inline XmlElement parse_xml(const std::string& text) { return detail::XmlParser(text).document(); }

// One time step as the index states it.
struct XdmfStep {
  double time = 0;
  long long points = 0;                        // particles
  std::map<std::string, long long> triangles;  // per mesh grid
};

// Checks `xdmf` as described at the top of this file; returns "" when it passes, otherwise
// what is wrong. `steps` receives the time steps in file order.
inline std::string check_xdmf_index(const std::filesystem::path& xdmf, std::vector<XdmfStep>* steps = nullptr) {
  if (steps) steps->clear();
  XmlElement root;
  try {
    root = parse_xml(detail::slurp_file(xdmf));
  } catch (const std::exception& e) {
    return e.what();
  }
  if (root.name != "Xdmf" || root.attrs["Version"] != "3.0") return "root is not <Xdmf Version=\"3.0\">";
  if (root.children.size() != 1 || root.children[0].name != "Domain") return "no single <Domain>";
  const XmlElement& dom = root.children[0];
  if (dom.children.size() != 1 || dom.children[0].name != "Grid") return "no single collection <Grid>";
  XmlElement coll = dom.children[0];
  if (coll.attrs["GridType"] != "Collection" || coll.attrs["CollectionType"] != "Temporal")
    return "the outer grid is not a temporal collection";

  const std::filesystem::path dir = xdmf.parent_path();
  std::map<std::string, hid_t> files;  // HDF5 files named by the DataItems, opened once
  std::string problem;
  long long frame = 0;
  for (XmlElement& g : coll.children) {
    char want[32];
    std::snprintf(want, sizeof want, "frame_%06lld", frame);
    if (g.name != "Grid" || g.attrs["Name"] != want ||
        (g.attrs["GridType"] != "Uniform" && g.attrs["GridType"] != "Collection")) {
      problem =
          "grid " + std::to_string(frame) + " is not <Grid Name=\"" + want + "\" GridType=\"Uniform\"> or a collection";
      break;
    }
    XdmfStep st;
    bool has_time = false, has_geometry = false;
    std::vector<const XmlElement*> leaves, items;
    if (g.attrs["GridType"] == "Uniform") leaves.push_back(&g);
    for (XmlElement& c : g.children) {
      if (c.name == "Time") {
        has_time = true;
        st.time = std::stod(c.attrs["Value"]);
      } else if (c.name == "Grid") {
        leaves.push_back(&c);
      }
    }
    auto get = [](const XmlElement& e, const char* key) {
      const auto a = e.attrs.find(key);
      return a == e.attrs.end() ? std::string() : a->second;
    };
    for (const XmlElement* leaf : leaves) {
      if (leaf != &g && get(*leaf, "GridType") != "Uniform") {
        problem = std::string(want) + ": a grid inside the collection is not Uniform";
        break;
      }
      for (const XmlElement& c : leaf->children) {
        if (c.name == "Topology") {
          const std::string type = get(c, "TopologyType");
          const long long n = std::atoll(get(c, "NumberOfElements").c_str());
          if (type == "Polyvertex")
            st.points = n;
          else if (type == "Triangle")
            st.triangles[get(*leaf, "Name")] = n;
          else
            problem = std::string(want) + ": topology " + type;
          for (const XmlElement& d : c.children) items.push_back(&d);
        } else if (c.name == "Geometry" || c.name == "Attribute") {
          has_geometry = has_geometry || c.name == "Geometry";
          if (c.children.size() != 1 || c.children[0].name != "DataItem") {
            problem = std::string(want) + ": " + c.name + " without one DataItem";
            break;
          }
          items.push_back(&c.children[0]);
        }
      }
      if (!problem.empty()) break;
    }
    if (leaves.empty() || (leaves[0] != &g && g.attrs["CollectionType"] != "Spatial"))
      problem = std::string(want) + ": neither a Uniform grid nor a spatial collection of grids";
    if (!problem.empty()) break;
    if (!has_time || !has_geometry) {
      problem = std::string(want) + ": no Time or no Geometry";
      break;
    }
    for (const XmlElement* it : items) {
      const std::string ref = it->text;
      const std::size_t colon = ref.find(':');
      const auto at = it->attrs.find("Dimensions");
      if (colon == std::string::npos || at == it->attrs.end() || it->attrs.at("Format") != "HDF") {
        problem = std::string(want) + ": DataItem '" + ref + "' is not FILE:/PATH in HDF format with Dimensions";
        break;
      }
      const std::string file = ref.substr(0, colon), obj = ref.substr(colon + 1);
      char prefix[32];
      std::snprintf(prefix, sizeof prefix, "/frames/%06lld/", frame);
      const bool in_walls = obj.rfind("/walls/", 0) == 0;
      if (obj.rfind(prefix, 0) != 0 && !in_walls) {
        problem = std::string(want) + ": DataItem '" + ref + "' is not in " + prefix + " or /walls/";
        break;
      }
      auto f = files.find(file);
      if (f == files.end()) {
        const std::string p = (dir / file).string();
        f = files.emplace(file, H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)).first;
      }
      if (f->second < 0) {
        problem = "cannot open " + file + " beside the index";
        break;
      }
      // Every link on the way must exist (H5Lexists fails on a missing intermediate group).
      bool found = true;
      for (std::size_t slash = obj.find('/', 1); found; slash = obj.find('/', slash + 1)) {
        found = H5Lexists(f->second, obj.substr(0, slash).c_str(), H5P_DEFAULT) > 0;
        if (slash == std::string::npos) break;
      }
      const hid_t d = found ? H5Dopen2(f->second, obj.c_str(), H5P_DEFAULT) : -1;
      if (d < 0) {
        problem = std::string(want) + ": no dataset " + ref;
        break;
      }
      const hid_t s = H5Dget_space(d);
      std::vector<hsize_t> dims(std::size_t(std::max(0, H5Sget_simple_extent_ndims(s))));
      H5Sget_simple_extent_dims(s, dims.data(), nullptr);
      H5Sclose(s);
      H5Dclose(d);
      std::string have;
      for (hsize_t k : dims) have += (have.empty() ? "" : " ") + std::to_string(k);
      if (detail::split(at->second) != detail::split(have)) {
        problem = std::string(want) + ": " + ref + " has dimensions " + have + ", the index says " + at->second;
        break;
      }
    }
    if (!problem.empty()) break;
    if (steps) steps->push_back(st);
    ++frame;
  }
  // Every indexed frame is complete in the HDF5 file: /frames count covers it.
  for (auto& [file, f] : files) {
    if (f < 0) continue;
    if (problem.empty()) {
      long long count = -1;
      const hid_t g = H5Gopen2(f, "frames", H5P_DEFAULT);
      const hid_t a = g >= 0 ? H5Aopen(g, "count", H5P_DEFAULT) : -1;
      if (a >= 0) H5Aread(a, H5T_NATIVE_LLONG, &count);
      if (a >= 0) H5Aclose(a);
      if (g >= 0) H5Gclose(g);
      if (count < frame)
        problem = file + ": /frames count " + std::to_string(count) + " < " + std::to_string(frame) + " indexed frames";
    }
    H5Fclose(f);
  }
  return problem;
}

}  // namespace tumbler::test
