// User meshes (OBJ, PLY, STL, glTF, GLB) and the Stanford bunny go through Blender's importers
// and come out upright, normalized and scaled to the requested image height.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <fstream>

#include "insertion_test_util.h"
#include "stimuli/render_layers.h"

namespace percal::stimuli {
namespace {

namespace fs = std::filesystem;

// A tall column (0.25 x 0.25 x 1, scaled by 7 and offset so normalization matters), as
// triangles; `y_up` puts its long axis along +y (OBJ's convention) instead of +z.
std::vector<std::array<Eigen::Vector3d, 3>> Column(bool y_up) {
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 8; ++i) v.push_back(7.0 * Eigen::Vector3d((i & 1) * 0.25 + 2, (i >> 1 & 1) * 0.25 - 1, (i >> 2 & 1) * 1.0 + 0.5));
  const int faces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                            {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  std::vector<std::array<Eigen::Vector3d, 3>> tris;
  for (const auto& f : faces) {
    std::array<Eigen::Vector3d, 3> t;
    for (int k = 0; k < 3; ++k) t[k] = y_up ? Eigen::Vector3d(v[f[k]].x(), v[f[k]].z(), -v[f[k]].y()) : v[f[k]];
    tris.push_back(t);
  }
  return tris;
}

void WriteObj(const fs::path& p) {
  std::ofstream o(p);
  int n = 0;
  for (const auto& t : Column(true)) {
    for (const auto& v : t) o << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
    o << "f " << n + 1 << " " << n + 2 << " " << n + 3 << "\n";
    n += 3;
  }
}

void WritePly(const fs::path& p) {
  const auto tris = Column(false);
  std::ofstream o(p);
  o << "ply\nformat ascii 1.0\nelement vertex " << 3 * tris.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
    << "element face " << tris.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& t : tris)
    for (const auto& v : t) o << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (size_t i = 0; i < tris.size(); ++i) o << "3 " << 3 * i << " " << 3 * i + 1 << " " << 3 * i + 2 << "\n";
}

void WriteStl(const fs::path& p) {
  std::ofstream o(p);
  o << "solid column\n";
  for (const auto& t : Column(false)) {
    const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]).normalized();
    o << "facet normal " << n.x() << " " << n.y() << " " << n.z() << "\nouter loop\n";
    for (const auto& v : t) o << "vertex " << v.x() << " " << v.y() << " " << v.z() << "\n";
    o << "endloop\nendfacet\n";
  }
  o << "endsolid column\n";
}

// The column's triangles as glTF's binary buffer: little-endian float32 positions, Y-up (glTF's
// convention), non-indexed; `min` and `max` are the POSITION accessor's required bounds.
std::string GltfPositions(std::array<float, 3>& min, std::array<float, 3>& max) {
  std::string bytes;
  min = {1e30f, 1e30f, 1e30f}, max = {-1e30f, -1e30f, -1e30f};
  for (const auto& t : Column(true))
    for (const auto& v : t)
      for (int k = 0; k < 3; ++k) {
        const float f = float(v[k]);
        min[k] = std::min(min[k], f), max[k] = std::max(max[k], f);
        char b[4];
        std::memcpy(b, &f, 4);  // x86 and ARM hosts are little-endian, as glTF requires
        bytes.append(b, 4);
      }
  return bytes;
}

std::string Base64(const std::string& in) {
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    const uint32_t n = uint32_t(uint8_t(in[i])) << 16 | (i + 1 < in.size() ? uint32_t(uint8_t(in[i + 1])) << 8 : 0) |
                       (i + 2 < in.size() ? uint32_t(uint8_t(in[i + 2])) : 0);
    out += abc[n >> 18 & 63], out += abc[n >> 12 & 63];
    out += i + 1 < in.size() ? abc[n >> 6 & 63] : '=';
    out += i + 2 < in.size() ? abc[n & 63] : '=';
  }
  return out;
}

// A glTF 2.0 document with one mesh node; `uri` empty means the GLB's own binary chunk.
nlohmann::json GltfDocument(size_t byte_length, const std::array<float, 3>& min, const std::array<float, 3>& max,
                            const std::string& uri) {
  nlohmann::json buffer = {{"byteLength", byte_length}};
  if (!uri.empty()) buffer["uri"] = uri;
  return {{"asset", {{"version", "2.0"}}},
          {"scene", 0},
          {"scenes", {{{"nodes", {0}}}}},
          {"nodes", {{{"mesh", 0}, {"name", "column"}}}},
          {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"mode", 4}}}}}}},
          {"buffers", {buffer}},
          {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", byte_length}}}},
          {"accessors", {{{"bufferView", 0}, {"componentType", 5126}, {"count", byte_length / 12}, {"type", "VEC3"},
                          {"min", {min[0], min[1], min[2]}}, {"max", {max[0], max[1], max[2]}}}}}};
}

void WriteGltf(const fs::path& p) {
  std::array<float, 3> min, max;
  const std::string bin = GltfPositions(min, max);
  std::ofstream(p) << GltfDocument(bin.size(), min, max, "data:application/octet-stream;base64," + Base64(bin)).dump(1);
}

void WriteGlb(const fs::path& p) {
  std::array<float, 3> min, max;
  std::string bin = GltfPositions(min, max);
  std::string text = GltfDocument(bin.size(), min, max, "").dump();
  text.resize((text.size() + 3) / 4 * 4, ' ');  // chunks are 4-byte aligned: JSON pads with spaces,
  bin.resize((bin.size() + 3) / 4 * 4, '\0');   // binary with zeros
  auto u32 = [](uint32_t v) { return std::string{char(v & 255), char(v >> 8 & 255), char(v >> 16 & 255), char(v >> 24 & 255)}; };
  std::ofstream o(p, std::ios::binary);
  o << "glTF" << u32(2) << u32(uint32_t(12 + 8 + text.size() + 8 + bin.size())) << u32(uint32_t(text.size())) << "JSON" << text
    << u32(uint32_t(bin.size())) << "BIN" << std::string(1, '\0') << bin;
}

RenderJob MeshJob(const std::string& name, const std::string& mesh, const fs::path& dir) {
  RenderJob job;
  job.id = name;
  job.output = (dir / (name + ".exr")).string();
  job.cam = testing::SmallCamera(64, 48, 50, 0, 10, 0, 0);
  job.object = ObjectSpec{name, mesh};
  job.placement.ground_point = GroundPointThroughPixel(job.cam, Eigen::Vector2d(32, 40));
  job.placement.height_m = HeightForImageFraction(job.cam, job.placement.ground_point, 0.5);
  job.environment_color = Eigen::Vector3d(0.8, 0.8, 0.8);
  job.settings.samples = 4;
  PrepareJobGeometry(job);
  return job;
}

TEST(MeshImport, ObjPlyStlGltfGlbAndTheBunnyStandUprightAtTheRequestedHeight) {
  const auto dir = testing::TempDir("meshes");
  WriteObj(dir / "column.obj");
  WritePly(dir / "column.ply");
  WriteStl(dir / "column.stl");
  WriteGltf(dir / "column.gltf");
  WriteGlb(dir / "column.glb");
  std::vector<RenderJob> jobs;
  for (const std::string ext : {"obj", "ply", "stl", "gltf", "glb"}) jobs.push_back(MeshJob(ext, dir / ("column." + ext), dir));
  const bool bunny = fs::is_regular_file(StanfordBunnyMesh());
  if (bunny) jobs.push_back(MeshJob("bunny", StanfordBunnyMesh(), dir));
  testing::RenderOrFail(jobs, dir);
  for (const auto& job : jobs) {
    const PixelRect b = MaskBounds(LoadRenderLayers(job.output, job.border));
    ASSERT_FALSE(b.Empty()) << job.id;
    // The bunny is deep: its footprint's near edge reaches below the ground point's pixel.
    const double tolerance = job.id == "bunny" ? 4 : 2;
    EXPECT_NEAR(b.y1 - b.y0, 24, tolerance) << job.id << ": image height";
    EXPECT_NEAR(b.y1, 40, tolerance) << job.id << ": stands on the insertion pixel";
    if (job.id != "bunny") {
      EXPECT_LT(b.x1 - b.x0, 0.5 * (b.y1 - b.y0)) << job.id << ": the column is lying down";
    }
  }
  if (!bunny) GTEST_SKIP() << "bunny not checked: " << StanfordBunnyMesh() << " is missing (run scripts/setup.sh)";
}

TEST(MeshImport, MissingOrUnsupportedMeshIsReported) {
  const auto dir = testing::TempDir("meshes_bad");
  std::ofstream(dir / "x.fbx") << "not a mesh";
  RenderJob missing = MeshJob("missing", dir / "nope.obj", dir), unsupported = MeshJob("fbx", dir / "x.fbx", dir);
  BlenderOptions o;
  o.work_dir = dir.string();
  o.retries = 0;
  const auto out = RunBlenderJobs({missing, unsupported}, o);
  EXPECT_FALSE(out.at("missing").ok);
  EXPECT_NE(out.at("missing").reason.find("not found"), std::string::npos) << out.at("missing").reason;
  EXPECT_FALSE(out.at("fbx").ok);
  EXPECT_NE(out.at("fbx").reason.find("unsupported"), std::string::npos) << out.at("fbx").reason;
}

}  // namespace
}  // namespace percal::stimuli
