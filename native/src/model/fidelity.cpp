#include "popup/fidelity.h"

#include "popup/pattern.h"

#include <cmath>

#include "exact_polygons.h"
#include "popup/error.h"
#include "popup/motion.h"

namespace popup {

CoverageAreas coverage_areas(const Mechanism& mechanism, const Pattern& source, const Pattern& target) {
  CoverageAreas areas;
  areas.paper = picture_area(mechanism);
  const Pattern* patterns[2] = {&source, &target};
  for (int state = 0; state < 2; ++state) {
    const std::vector<Pose> poses = patch_poses(mechanism, static_cast<double>(state));
    exact::Region paper;
    for (const Patch& p : mechanism.patches) {
      if (!is_picture(p)) continue;
      const Pose& pose = poses[static_cast<size_t>(p.id)];
      Polygon2 footprint;
      for (const Vec2& v : p.polygon) footprint.push_back((pose * lift(v)).head<2>());
      if (const std::optional<exact::Polygon> e = exact::from(footprint)) paper.join(*e);
    }
    const exact::Region picture = exact::picture_region(*patterns[state]);
    exact::Region redundant = paper, unrepresented = picture;
    redundant.difference(picture);
    unrepresented.difference(paper);
    areas.seen[state] = exact::area(paper);
    areas.picture[state] = exact::area(picture);
    areas.redundant[state] = exact::area(redundant);
    areas.unrepresented[state] = exact::area(unrepresented);
  }
  return areas;
}

Fidelity fidelity(const CoverageAreas& a) {
  Fidelity f;
  for (int s = 0; s < 2; ++s) {
    const double shared = a.seen[s] - a.redundant[s];
    const double either = a.picture[s] + a.redundant[s];
    f.iou[s] = either > 0 ? shared / either : 0.0;
    f.redundant_share[s] = a.seen[s] > 0 ? a.redundant[s] / a.seen[s] : 0.0;
    f.unrepresented_share[s] = a.picture[s] > 0 ? a.unrepresented[s] / a.picture[s] : 1.0;
  }
  return f;
}

Fidelity fidelity(const Mechanism& mechanism, const Pattern& source, const Pattern& target) {
  return fidelity(coverage_areas(mechanism, source, target));
}

nlohmann::json to_json(const Fidelity& f) {
  return {{"iou", {f.iou[0], f.iou[1]}},
          {"redundant_share", {f.redundant_share[0], f.redundant_share[1]}},
          {"unrepresented_share", {f.unrepresented_share[0], f.unrepresented_share[1]}}};
}

Fidelity fidelity_from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": expected an object {iou, redundant_share, unrepresented_share}");
  Fidelity f;
  auto pair = [&](const char* key, double out[2]) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_array() || it->size() != 2)
      throw Error(where + "." + key + ": expected two numbers, one per flat state");
    for (int s = 0; s < 2; ++s) {
      const nlohmann::json& v = (*it)[static_cast<size_t>(s)];
      if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0 || v.get<double>() > 1)
        throw Error(where + "." + key + "[" + std::to_string(s) + "]: expected a share from 0 to 1");
      out[s] = v.get<double>();
    }
  };
  pair("iou", f.iou);
  pair("redundant_share", f.redundant_share);
  pair("unrepresented_share", f.unrepresented_share);
  return f;
}

}  // namespace popup
