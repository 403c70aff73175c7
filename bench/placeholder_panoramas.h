// Four stand-in panoramas for benchmarks that draw designs at the paper's counts: `percal
// design` reads only the panorama list (names and scene tags), never the pixels.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

namespace percal::bench {

// Writes street, plaza, forest and hall (.exr placeholders) and their panoramas.txt into
// `dir`; returns the list's path.
inline std::string WritePlaceholderPanoramas(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::ofstream list(dir / "panoramas.txt");
  for (const std::string name : {"street", "plaza", "forest", "hall"}) {
    std::ofstream(dir / (name + ".exr")) << "placeholder: the design never reads the pixels\n";
    list << name << ".exr " << (name == "forest" ? "nature outdoor" : name == "hall" ? "indoor indoor" : "urban outdoor") << "\n";
  }
  return (dir / "panoramas.txt").string();
}

}  // namespace percal::bench
