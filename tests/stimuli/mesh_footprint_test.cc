#include "stimuli/mesh_footprint.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>

#include "stimuli/render_job.h"
#include "tests/stimuli/temp_dir.h"

namespace percal::stimuli {
namespace {

using testing::TempDir;

// A box 2 wide (x), 1 deep and 4 tall along the file's up axis, off the origin: radius
// hypot(1, 0.5) / 4 after Blender's normalization.
const double kBoxRadius = std::hypot(1.0, 0.5) / 4;

TEST(MeshFootprint, ObjIsYUp) {
  TempDir dir;
  std::ofstream(dir / "box.obj") << "# box\nv 5 10 3\nv 7 14 4\nv 5 14 3\nv 7 10 4\nvn 0 1 0\nf 1 2 3\n";
  ASSERT_TRUE(MeshFootprintRadius(dir / "box.obj"));
  EXPECT_NEAR(*MeshFootprintRadius(dir / "box.obj"), kBoxRadius, 1e-9);
}

TEST(MeshFootprint, AsciiAndBinaryStlAreZUp) {
  TempDir dir;
  std::ofstream(dir / "a.stl") << "solid s\nfacet normal 0 0 1\nouter loop\nvertex 5 3 10\nvertex 7 4 14\nvertex 5 4 12\n"
                                  "endloop\nendfacet\nendsolid s\n";
  EXPECT_NEAR(MeshFootprintRadius(dir / "a.stl").value_or(-1), kBoxRadius, 1e-9);
  std::ofstream b(dir / "b.stl", std::ios::binary);
  char header[80] = {};
  const std::uint32_t n = 1;
  const float tri[12] = {0, 0, 1, 5, 3, 10, 7, 4, 14, 5, 4, 12};
  b.write(header, 80), b.write(reinterpret_cast<const char*>(&n), 4), b.write(reinterpret_cast<const char*>(tri), 48), b.write("\0\0", 2);
  b.close();
  EXPECT_NEAR(MeshFootprintRadius(dir / "b.stl").value_or(-1), kBoxRadius, 1e-6);
}

TEST(MeshFootprint, AsciiAndBinaryPlyAreZUp) {
  TempDir dir;
  std::ofstream(dir / "a.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                  "property uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                  "5 3 10 1\n7 4 14 2\n5 4 12 3\n3 0 1 2\n";
  EXPECT_NEAR(MeshFootprintRadius(dir / "a.ply").value_or(-1), kBoxRadius, 1e-6);
  std::ofstream b(dir / "b.ply", std::ios::binary);
  b << "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  const double v[9] = {5, 3, 10, 7, 4, 14, 5, 4, 12};
  b.write(reinterpret_cast<const char*>(v), sizeof v);
  b.close();
  EXPECT_NEAR(MeshFootprintRadius(dir / "b.ply").value_or(-1), kBoxRadius, 1e-9);
}

TEST(MeshFootprint, UnreadFormatsAndFlatMeshesCountAsUnknown) {
  TempDir dir;
  std::ofstream(dir / "flat.obj") << "v 0 1 0\nv 3 1 2\n";
  std::ofstream(dir / "m.glb") << "glTF";
  EXPECT_FALSE(MeshFootprintRadius(dir / "flat.obj"));
  EXPECT_FALSE(MeshFootprintRadius(dir / "m.glb"));
  EXPECT_FALSE(MeshFootprintRadius(dir / "missing.obj"));
  EXPECT_EQ(FootprintRadius({"horse", dir / "m.glb"}), kUnknownFootprint);
}

TEST(MeshFootprint, TheStanfordBunnyIsNarrowerThanItsHeight) {
  const auto r = MeshFootprintRadius(StanfordBunnyMesh());
  ASSERT_TRUE(r) << StanfordBunnyMesh();
  // The bunny is about as long as it is tall: from above, a radius of ~0.57 heights.
  EXPECT_GT(*r, 0.45);
  EXPECT_LT(*r, 0.7);
  EXPECT_EQ(FootprintRadius({"stanford_bunny", StanfordBunnyMesh()}), *r);
}

}  // namespace
}  // namespace percal::stimuli
