#include "measure/column_spec.h"

#include <sstream>
#include <stdexcept>
#include <vector>

namespace percal::measure {

namespace {

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::stringstream ss(s);
  std::string part;
  while (std::getline(ss, part, sep)) parts.push_back(part);
  if (!s.empty() && s.back() == sep) parts.push_back("");
  return parts;
}

}  // namespace

const char* ColumnSpecHelp() {
  return "COLUMN=QUANTITY[:UNIT][:SIGN] with QUANTITY:UNIT one of pitch:deg|rad[:down|up], "
         "midpoint:measure|paper|fraction|pixels, roll:deg|rad[:right-up|right-down], hfov:deg|rad, vfov:deg|rad "
         "(effective FoV of the lens), hfov_focal:deg|rad, vfov_focal:deg|rad (2 atan(size / 2f), the lens being the same "
         "role's k1 or xi column, none = pinhole), focal:px|px@N|35mm, xi, k1:brown|division (angles default to degrees; pitch down = positive tilts the camera down, "
         "roll right-up = positive raises the camera's right side, both percal's defaults)";
}

Parameter ColumnSpec::parameter() const {
  switch (quantity) {
    case Quantity::kPitch:
    case Quantity::kMidpoint: return Parameter::kPitch;
    case Quantity::kRoll: return Parameter::kRoll;
    case Quantity::kHfov:
    case Quantity::kVfov:
    case Quantity::kHfovFocal:
    case Quantity::kVfovFocal:
    case Quantity::kFocal: return Parameter::kHfov;
    case Quantity::kXi:
    case Quantity::kK1: return Parameter::kXi;
  }
  return Parameter::kXi;
}

ColumnSpec ParseColumnSpec(const std::string& text) {
  auto bad = [&](const std::string& why) {
    return std::invalid_argument("column declaration '" + text + "': " + why + "; expected " + ColumnSpecHelp());
  };
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw bad("missing COLUMN=");
  ColumnSpec spec;
  spec.text = text;
  spec.column = text.substr(0, eq);
  const auto parts = Split(text.substr(eq + 1), ':');
  if (parts.empty() || parts[0].empty()) throw bad("missing quantity");
  const std::string& q = parts[0];
  const std::string unit = parts.size() > 1 ? parts[1] : "";
  const std::string sign = parts.size() > 2 ? parts[2] : "";
  if (parts.size() > 3) throw bad("too many ':' parts");
  auto angle_unit = [&] {
    if (unit.empty() || unit == "deg") return false;
    if (unit == "rad") return true;
    throw bad("unit '" + unit + "' (deg or rad)");
  };
  auto no_more = [&](size_t allowed) {
    if (parts.size() > allowed) throw bad("'" + q + "' takes " + (allowed == 1 ? "no unit" : "no sign"));
  };
  if (q == "pitch") {
    spec.quantity = Quantity::kPitch;
    spec.radians = angle_unit();
    if (sign == "up") spec.flip_sign = true;
    else if (!sign.empty() && sign != "down") throw bad("pitch sign '" + sign + "' (down or up)");
  } else if (q == "roll") {
    spec.quantity = Quantity::kRoll;
    spec.radians = angle_unit();
    if (sign == "right-down") spec.flip_sign = true;
    else if (!sign.empty() && sign != "right-up") throw bad("roll sign '" + sign + "' (right-up or right-down)");
  } else if (q == "midpoint") {
    spec.quantity = Quantity::kMidpoint;
    const auto u = camera::ParseMidpointUnit(unit.empty() ? "measure" : unit);
    if (!u) throw bad("midpoint unit '" + unit + "' (measure, paper, fraction, pixels)");
    spec.midpoint_unit = *u;
    no_more(2);
  } else if (q == "hfov" || q == "vfov") {
    spec.quantity = q == "hfov" ? Quantity::kHfov : Quantity::kVfov;
    spec.radians = angle_unit();
    no_more(2);
  } else if (q == "hfov_focal" || q == "vfov_focal") {
    spec.quantity = q == "hfov_focal" ? Quantity::kHfovFocal : Quantity::kVfovFocal;
    spec.radians = angle_unit();
    no_more(2);
  } else if (q == "focal") {
    spec.quantity = Quantity::kFocal;
    if (unit == "35mm") {
      spec.focal_35mm = true;
    } else if (unit.rfind("px@", 0) == 0) {
      const std::string n = unit.substr(3);
      if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos || n.size() > 6 || std::stoi(n) < 1)
        throw bad("focal unit '" + unit + "' (px@N with N the reference image width in pixels, e.g. px@299)");
      spec.focal_reference_width = std::stoi(n);
    } else if (unit != "px") {
      throw bad("focal unit '" + unit + "' (px, px@N or 35mm)");
    }
    no_more(2);
  } else if (q == "xi") {
    spec.quantity = Quantity::kXi;
    no_more(1);
  } else if (q == "k1") {
    spec.quantity = Quantity::kK1;
    if (unit == "division") spec.k1_division = true;
    else if (unit != "brown") throw bad("k1 model '" + unit + "' (brown or division)");
    no_more(2);
  } else {
    throw bad("unknown quantity '" + q + "'");
  }
  return spec;
}

}  // namespace percal::measure
