// The built-in procedural objects: the one catalogue of their names and footprints. Blender
// builds each by name (renderer_scripts/object_library.py, build_builtin); the job JSON
// carries the name, so the Python side keeps no list of its own (test_stimuli's
// BuiltinObjects test checks the two agree).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace percal::stimuli {

struct BuiltinObject {
  std::string name;
  // Radius of the object's footprint on the ground, in object heights (its base's bounding
  // circle about the z axis, the object normalized to height 1).
  double footprint_radius;
  // Flat vertical faces, evenly spaced about z, the first one's normal along +x at rotation 0
  // (0: none). The design turns such objects away from face-on (object_orientation.h).
  int flat_faces = 0;
};

const std::vector<BuiltinObject>& BuiltinObjectCatalogue();
// The catalogue's names, in its order.
const std::vector<std::string>& BuiltinObjects();
// The footprint radius of the built-in `name`; nullopt when there is no such built-in.
std::optional<double> BuiltinFootprintRadius(const std::string& name);
// The flat vertical faces of the built-in `name`; 0 for round objects and for names that are
// not built-ins (imported meshes).
int BuiltinFlatFaces(const std::string& name);
// "sphere, cone, ..." for help texts and messages.
std::string BuiltinObjectNames();

}  // namespace percal::stimuli
