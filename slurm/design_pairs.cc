#include "slurm/design_pairs.h"

#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace percal::slurm {

namespace fs = std::filesystem;

std::vector<std::string> DesignPairIds(const fs::path& design) {
  std::ifstream in(design);
  if (!in) throw std::invalid_argument("cannot read design " + design.string());
  std::stringstream text;
  text << in.rdbuf();
  std::vector<nlohmann::json> pairs;
  const auto whole = nlohmann::json::parse(text.str(), nullptr, false);
  if (whole.is_object() && whole.contains("pairs") && whole["pairs"].is_array()) {
    pairs.assign(whole["pairs"].begin(), whole["pairs"].end());
  } else {
    std::istringstream lines(text.str());
    int n = 0;
    for (std::string line; std::getline(lines, line);) {
      ++n;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      auto j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_discarded())
        throw std::invalid_argument(design.string() + ":" + std::to_string(n) + ": neither a design object nor JSON Lines");
      pairs.push_back(std::move(j));
    }
  }
  std::vector<std::string> ids;
  std::set<std::string> seen;
  for (const auto& p : pairs) {
    if (!p.is_object() || !p.contains("id") || !p["id"].is_string())
      throw std::invalid_argument(design.string() + ": pair " + std::to_string(ids.size() + 1) + " has no string id");
    const auto id = p["id"].get<std::string>();
    if (!seen.insert(id).second) throw std::invalid_argument(design.string() + ": pair id '" + id + "' given twice");
    ids.push_back(id);
  }
  if (ids.empty()) throw std::invalid_argument(design.string() + ": the design has no pairs");
  return ids;
}

}  // namespace percal::slurm
