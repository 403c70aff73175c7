#include "slurm/design_pairs.h"

#include <set>
#include <stdexcept>

#include "stimuli/design.h"

namespace percal::slurm {

std::vector<std::string> DesignPairIds(const std::filesystem::path& design) {
  std::vector<std::string> ids;
  std::set<std::string> seen;
  for (const auto& pair : stimuli::LoadDesign(design.string()).pairs) {
    if (!seen.insert(pair.id).second) throw std::invalid_argument(design.string() + ": pair id '" + pair.id + "' given twice");
    ids.push_back(pair.id);
  }
  if (ids.empty()) throw std::invalid_argument(design.string() + ": the design has no pairs");
  return ids;
}

}  // namespace percal::slurm
