#include "stimuli/builtin_objects.h"

namespace percal::stimuli {

const std::vector<BuiltinObject>& BuiltinObjectCatalogue() {
  // Only the prism has flat vertical faces: the rocket's fins are thin blades on a round body,
  // the lattice tower's sides are open braces that lean from vertical (24 degrees at the base).
  static const std::vector<BuiltinObject> catalogue = {
      {"sphere", 0.5},         {"cone", 0.35},          {"square_prism", 0.25, 4},
      {"toy_rocket", 0.31},    {"metal_barrel", 0.36},  {"lattice_tower", 0.43}};
  return catalogue;
}

const std::vector<std::string>& BuiltinObjects() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& o : BuiltinObjectCatalogue()) out.push_back(o.name);
    return out;
  }();
  return names;
}

std::optional<double> BuiltinFootprintRadius(const std::string& name) {
  for (const auto& o : BuiltinObjectCatalogue())
    if (o.name == name) return o.footprint_radius;
  return std::nullopt;
}

int BuiltinFlatFaces(const std::string& name) {
  for (const auto& o : BuiltinObjectCatalogue())
    if (o.name == name) return o.flat_faces;
  return 0;
}

std::string BuiltinObjectNames() {
  std::string out;
  for (const auto& n : BuiltinObjects()) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace percal::stimuli
