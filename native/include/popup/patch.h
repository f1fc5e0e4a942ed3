// The pieces of paper and what joins them, as laid out flat in the
// untransformed state (z = 0, front facing +z).
#pragma once

#include <string>

#include "popup/geometry.h"

namespace popup {

enum class PatchRole { Ground, Tab, Mechanism, Extended, Slide };
const char* to_string(PatchRole role);
PatchRole patch_role_from_string(const std::string& name);  // throws popup::Error

// A planar polygon of paper with a front and a back.
struct Patch {
  int id = 0;
  PatchRole role = PatchRole::Mechanism;
  int node = -1;        // linkage tree node; -1 for the pull-tab
  int index = 0;        // T1..T4 within its mechanism; 0 for EP and slide patches
  Polygon2 polygon;     // counter-clockwise
  int body = 0;         // rigid body it belongs to; body 0 is the ground
  int glued_to = -1;    // patch it is glued onto (same body), or -1
  // Which face of the patch it is glued to, +1 front (+z) or -1 back; it
  // decides the stacking of coplanar pieces of one body.
  int glued_side = 0;
};

// The name a user sees for a patch, the same in messages, on the blueprint and
// in Blender: "ground", "T2 of node 1", "pull-tab T3", "extended patch of
// node 2", "slide patch of node 4". Unique within a design.
std::string patch_name(const Patch& patch);
// A patch as messages name it: "patch 5 (T2 of node 1)" (the add-on swaps
// the whole for the object's name).
std::string describe_patch(const Patch& patch);

// Part of the picture the pop-up shows: every patch but the pull-tab's.
inline bool is_picture(const Patch& patch) { return patch.role != PatchRole::Tab; }

// A segment shared by two patches, about which they rotate.
struct Hinge {
  int id = 0;
  int patches[2] = {-1, -1};
  Vec2 line[2] = {Vec2::Zero(), Vec2::Zero()};
  int node = -1;        // the mechanism it belongs to (-1: pull-tab)
  int index = 0;        // h1..h4 of a mechanism; 0 for a slide patch's hinge
};

// A straight cut in a patch through which a slide patch passes.
struct Slit {
  int patch = -1;
  int slide_patch = -1;
  Vec2 line[2] = {Vec2::Zero(), Vec2::Zero()};
};

}  // namespace popup
