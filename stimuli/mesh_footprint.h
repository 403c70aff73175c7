// The footprint of a user mesh on the ground: the radius, in object heights, of the smallest
// vertical cylinder about the mesh's axis that holds it, once Blender has imported and
// normalized it (renderer_scripts/object_library.py: base at z = 0, bounding-box centre on the
// z axis, height 1). percal design needs it to fit the object inside a picked ground spot, and
// the render job to bound its shadow, without starting Blender.
//
// AXES: as Blender 3.4's importers turn them: OBJ and glTF are y up, PLY and STL z up.
// FORMATS read here: OBJ, STL (ASCII and binary), PLY (ASCII and binary little-endian, float or
// double x y z). glTF / GLB are not read (node transforms would have to be followed): they
// count with kUnknownFootprint, which is generous.
#pragma once

#include <optional>
#include <string>

namespace percal::stimuli {

constexpr double kUnknownFootprint = 1.0;  // object heights

// The radius, or nullopt when the format is not read here or the file has no vertices or no height.
std::optional<double> MeshFootprintRadius(const std::string& path);

}  // namespace percal::stimuli
