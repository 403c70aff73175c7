#include "synthetic_set.h"

#include <nlohmann/json.hpp>
#include <unistd.h>
#include <zlib.h>

#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace percal::study_server::testing {

namespace {

void PutU32(std::string& out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out += static_cast<char>((v >> shift) & 0xff);
}

void PutChunk(std::string& out, const char* type, const std::string& data) {
  PutU32(out, static_cast<uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  out += body;
  PutU32(out, static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()))));
}

// A solid-colour 8-bit RGB PNG, encoded with zlib (the PNG spec's chunks, filter 0 rows).
void WritePng(const std::filesystem::path& path, int w, int h, unsigned char r, unsigned char g, unsigned char b) {
  std::string raw;
  for (int y = 0; y < h; ++y) {
    raw += '\0';
    for (int x = 0; x < w; ++x) raw += static_cast<char>(r), raw += static_cast<char>(g), raw += static_cast<char>(b);
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress(reinterpret_cast<Bytef*>(packed.data()), &packed_size, reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size())) != Z_OK)
    throw std::runtime_error("zlib failed");
  packed.resize(packed_size);
  std::string png = "\x89PNG\r\n\x1a\n", header;
  PutU32(header, static_cast<uint32_t>(w));
  PutU32(header, static_cast<uint32_t>(h));
  header += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bit, RGB, deflate, filter 0, no interlace
  PutChunk(png, "IHDR", header);
  PutChunk(png, "IDAT", packed);
  PutChunk(png, "IEND", "");
  std::ofstream out(path, std::ios::binary);
  out << png;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

nlohmann::json Camera(double pitch, double roll, double hfov, double xi) {
  return {{"width", 512}, {"height", 384}, {"f_px", 443.4}, {"xi", xi}, {"pitch_deg", pitch}, {"roll_deg", roll},
          {"yaw_deg", 10.0}, {"hfov_deg", hfov}, {"vfov_deg", hfov * 0.78}, {"horizon_midpoint", 0.1}};
}

}  // namespace

std::filesystem::path FreshTempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("percal_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::filesystem::path WriteSyntheticSet(const std::filesystem::path& dir, const SyntheticSetOptions& o) {
  std::filesystem::create_directories(dir / "images");
  std::ofstream manifest(dir / "manifest.jsonl");
  const char* params[] = {"pitch", "roll", "hfov", "xi"};
  if (!o.write_images) {
    WritePng(dir / "images" / "shared_gt.png", o.width, o.height, 40, 160, 40);
    WritePng(dir / "images" / "shared_perturbed.png", o.width, o.height, 160, 40, 40);
  }
  for (int i = 0; i < o.trials + o.sentinels; ++i) {
    const bool sentinel = i >= o.trials;
    char id[32];
    std::snprintf(id, sizeof id, sentinel ? "sent-%04d" : "exp1-%05d", i);
    const std::string param = params[i % 4];
    const double step = 1 + i / 4;
    nlohmann::json deltas = {{"pitch_deg", 0.0}, {"roll_deg", 0.0}, {"hfov_deg", 0.0}, {"xi", 0.0}, {"horizon_midpoint", 0.0}};
    if (!sentinel) deltas[param == "xi" ? "xi" : param + "_deg"] = param == "xi" ? 0.05 * step : 2.0 * step;
    if (sentinel) deltas["roll_deg"] = 30.0;
    const std::string gt = "images/" + std::string(id) + "_gt.png", pert = "images/" + std::string(id) + "_perturbed.png";
    if (o.write_images) {
      WritePng(dir / gt, o.width, o.height, 40, static_cast<unsigned char>(100 + i % 100), 40);
      WritePng(dir / pert, o.width, o.height, static_cast<unsigned char>(100 + i % 100), 40, 40);
    }
    nlohmann::json line = {
        {"id", id}, {"kind", sentinel ? "sentinel" : "trial"}, {"experiment", sentinel ? "sentinels" : "exp1"},
        {"panorama", "pano" + std::to_string(i % 3) + ".exr"},
        {"scene", {{"type", i % 2 ? "urban" : "nature"}, {"indoor", i % 5 == 0}, {"tags", {i % 2 ? "urban" : "nature"}}}},
        {"gt_camera", Camera(5.0, -2.0, 60.0, 0.1)},
        {"perturbed_camera", Camera(5.0 + deltas["pitch_deg"].get<double>(), -2.0 + deltas["roll_deg"].get<double>(),
                                    60.0 + deltas["hfov_deg"].get<double>(), 0.1 + deltas["xi"].get<double>())},
        {"deltas", deltas},
        {"perturbed", sentinel ? nlohmann::json::array({"roll"}) : nlohmann::json::array({param})},
        {"object", {{"name", i % 2 ? "cone" : "bunny"}, {"rotation_deg", 10.0 * i}}},
        {"insertion_pixel", {256.5, 300.0}}, {"object_height_fraction", 0.3}, {"mean_brightness", 0.4},
        {"sentinel", sentinel ? nlohmann::json("tilted") : nlohmann::json(nullptr)},
        {"images", {{"gt", o.write_images ? gt : "images/shared_gt.png"}, {"perturbed", o.write_images ? pert : "images/shared_perturbed.png"}}}};
    // Quality figures (docs/formats.md) for the gallery: every seventh trial's object is cut by
    // the frame in its perturbed image, and its shading shrinks with the index.
    if (!sentinel) {
      const auto figures = [&](int at_edge) {
        return nlohmann::json{{"object_pixels", 400 + i}, {"object_clipped", 0.0}, {"shading_range", 0.5 - 0.01 * i},
                              {"background_clipped", 0.0}, {"noise_pixels", 800}, {"noise_rms", 0.5}, {"speckle", 0.0},
                              {"object_at_edge", at_edge}};
      };
      line["quality"] = {{"gt", figures(0)}, {"perturbed", figures(i % 7 == 3 ? 10 + i : 0)}};
    }
    manifest << line.dump() << "\n";
  }
  return dir;
}

}  // namespace percal::study_server::testing
