#include "stimuli/mesh_footprint.h"

#include <Eigen/Core>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

namespace percal::stimuli {

namespace {

using Points = std::vector<Eigen::Vector3d>;

std::string Lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

Points ReadObj(std::ifstream& in) {
  Points p;
  std::string line;
  while (std::getline(in, line)) {
    if (line.size() < 2 || line[0] != 'v' || !std::isspace(static_cast<unsigned char>(line[1]))) continue;
    std::istringstream s(line.substr(2));
    double x, y, z;
    if (s >> x >> y >> z) p.emplace_back(x, y, z);
  }
  return p;
}

Points ReadStl(std::ifstream& in) {
  Points p;
  char header[80];
  std::uint32_t count = 0;
  in.read(header, 80);
  in.read(reinterpret_cast<char*>(&count), 4);
  in.seekg(0, std::ios::end);
  const auto size = std::streamoff(in.tellg());
  if (in && size == 84 + std::streamoff(count) * 50) {  // binary: 50 bytes a triangle
    in.seekg(84);
    for (std::uint32_t t = 0; t < count; ++t) {
      float f[12];
      char attr[2];
      in.read(reinterpret_cast<char*>(f), sizeof f);
      in.read(attr, 2);
      for (int v = 1; v < 4; ++v) p.emplace_back(f[3 * v], f[3 * v + 1], f[3 * v + 2]);
    }
    return p;
  }
  in.clear();
  in.seekg(0);
  std::string word;
  while (in >> word)
    if (Lower(word) == "vertex") {
      double x, y, z;
      if (in >> x >> y >> z) p.emplace_back(x, y, z);
    }
  return p;
}

Points ReadPly(std::ifstream& in) {
  std::string line, format;
  long vertices = 0;
  bool in_vertex = false;
  std::vector<std::string> types, names;  // the vertex element's properties
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream s(line);
    std::string key;
    s >> key;
    if (key == "format") s >> format;
    if (key == "element") {
      std::string name;
      long n = 0;
      s >> name >> n;
      in_vertex = name == "vertex";
      if (in_vertex) vertices = n;
    }
    if (key == "property" && in_vertex) {
      std::string type, name;
      s >> type >> name;
      if (type == "list") return {};  // a list in the vertex element: not a layout read here
      types.push_back(type), names.push_back(name);
    }
    if (key == "end_header") break;
  }
  // The vertex element must come first (it does in every common writer) for this to hold.
  const auto at = [&](const char* n) { return int(std::find(names.begin(), names.end(), n) - names.begin()); };
  const int ix = at("x"), iy = at("y"), iz = at("z");
  if (ix == int(names.size()) || iy == int(names.size()) || iz == int(names.size())) return {};
  Points p;
  if (format == "ascii") {
    for (long v = 0; v < vertices && std::getline(in, line); ++v) {
      std::istringstream s(line);
      std::vector<double> values(names.size());
      for (double& d : values) s >> d;
      if (s) p.emplace_back(values[ix], values[iy], values[iz]);
    }
    return p;
  }
  if (format != "binary_little_endian") return {};
  auto size_of = [](const std::string& t) -> int {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
    if (t == "double" || t == "float64") return 8;
    return 0;
  };
  std::vector<int> offset(names.size());
  int stride = 0;
  for (size_t k = 0; k < names.size(); ++k) {
    if (size_of(types[k]) == 0) return {};
    offset[k] = stride, stride += size_of(types[k]);
  }
  auto value = [&](const char* row, int k) {
    if (types[k] == "double" || types[k] == "float64") {
      double d;
      std::memcpy(&d, row + offset[k], 8);
      return d;
    }
    float f;
    std::memcpy(&f, row + offset[k], 4);
    return double(f);
  };
  for (int k : {ix, iy, iz})
    if (types[k] != "float" && types[k] != "float32" && types[k] != "double" && types[k] != "float64") return {};
  std::vector<char> row(stride);
  for (long v = 0; v < vertices && in.read(row.data(), stride); ++v) p.emplace_back(value(row.data(), ix), value(row.data(), iy), value(row.data(), iz));
  return p;
}

}  // namespace

std::optional<double> MeshFootprintRadius(const std::string& path) {
  const std::string ext = Lower(path.substr(std::min(path.size(), path.rfind('.'))));
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  Points points;
  bool y_up = false;
  if (ext == ".obj") points = ReadObj(in), y_up = true;
  else if (ext == ".stl") points = ReadStl(in);
  else if (ext == ".ply") points = ReadPly(in);
  else return std::nullopt;
  if (points.empty()) return std::nullopt;
  // Blender's frame: (x, -z, y) for a y-up file; only the horizontal radius and the height matter.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (auto& q : points) {
    if (y_up) q = Eigen::Vector3d(q.x(), -q.z(), q.y());
    lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
  }
  const double height = hi.z() - lo.z();
  if (!(height > 0) || !std::isfinite(height)) return std::nullopt;
  const Eigen::Vector3d centre = (lo + hi) / 2;
  double radius = 0;
  for (const auto& q : points) radius = std::max(radius, std::hypot(q.x() - centre.x(), q.y() - centre.y()));
  return radius / height;
}

}  // namespace percal::stimuli
