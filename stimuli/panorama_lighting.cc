#include "stimuli/panorama_lighting.h"

#include <map>
#include <mutex>

namespace percal::stimuli {

std::shared_ptr<const PanoramaLighting> LightingOfPanorama(const std::string& path) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const PanoramaLighting>> cache;
  // One lock over the decode as well: two workers asking for the same new panorama decode it once.
  std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[path];
  if (!slot) {
    const EquirectImage panorama = LoadPanorama(path);
    auto lighting = std::make_shared<PanoramaLighting>();
    lighting->irradiance = GroundIrradianceOfImage(panorama);
    if (panorama.window.IsFullSphere()) lighting->ground = GroundLuminanceOfImage(panorama);
    slot = std::move(lighting);
  }
  return slot;
}

}  // namespace percal::stimuli
