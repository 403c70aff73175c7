#include "stimuli/image_statistics.h"

#include <algorithm>
#include <cmath>

namespace percal::stimuli {

double LogAverageLuminance(const OIIO::ImageBuf& image) {
  const auto& s = image.spec();
  double sum = 0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      float p[3];
      image.getpixel(x, y, p, 3);
      sum += std::log(1e-4 + std::max(0.0, Luminance(p)));
    }
  return std::exp(sum / std::max(1.0, double(s.width) * s.height));
}

double Percentile(std::vector<float> values, double q) {
  if (values.empty()) return 0;
  const size_t k = std::min(values.size() - 1, size_t(q * (values.size() - 1) + 0.5));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

}  // namespace percal::stimuli
