#include "stimuli/builtin_objects.h"

namespace percal::stimuli {

const std::vector<BuiltinObject>& BuiltinObjectCatalogue() {
  static const std::vector<BuiltinObject> catalogue = {
      {"sphere", 0.5},         {"cone", 0.35},          {"square_prism", 0.25},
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

std::string BuiltinObjectNames() {
  std::string out;
  for (const auto& n : BuiltinObjects()) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace percal::stimuli
