// The one catalogue of built-in objects (stimuli/builtin_objects.h) and Blender's builders
// (renderer_scripts/object_library.py) name the same objects.
#include "stimuli/builtin_objects.h"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "common/resource_dir.h"
#include "common/file_contents.h"

namespace percal::stimuli {
namespace {

// The names build_builtin dispatches on (`if name == "...":`).
std::set<std::string> PythonBuilders() {
  const std::string s = common::ReadFileContents(common::ResourcePath("renderer_scripts/object_library.py"));
  const auto begin = s.find("def build_builtin(");
  EXPECT_NE(begin, std::string::npos);
  const auto end = s.find("\ndef ", begin + 1);
  const std::string body = s.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
  std::set<std::string> names;
  const std::regex branch(R"(if name == \"([a-z_]+)\":)");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), branch); it != std::sregex_iterator(); ++it)
    names.insert((*it)[1]);
  return names;
}

TEST(BuiltinObjects, BlenderBuildsExactlyTheCatalogue) {
  const std::set<std::string> catalogue(BuiltinObjects().begin(), BuiltinObjects().end());
  EXPECT_EQ(catalogue.size(), BuiltinObjects().size()) << "a name appears twice";
  EXPECT_EQ(PythonBuilders(), catalogue);
}

TEST(BuiltinObjects, FootprintsAreWithinTheUnitHeight) {
  for (const auto& o : BuiltinObjectCatalogue()) {
    EXPECT_GT(o.footprint_radius, 0) << o.name;
    EXPECT_LE(o.footprint_radius, 1) << o.name;
    EXPECT_EQ(BuiltinFootprintRadius(o.name), o.footprint_radius);
  }
  EXPECT_FALSE(BuiltinFootprintRadius("stanford_bunny").has_value());  // a mesh, not a built-in
  EXPECT_EQ(BuiltinObjectNames().substr(0, 8), "sphere, ");
}

}  // namespace
}  // namespace percal::stimuli
