// Habitual folds: where an adult face keeps fine lines at rest, and which way they run.
//
// Fine lines are the folds that expressions make again and again, left in the skin (forehead
// lines from the frontalis, AU1+2; glabellar lines from the corrugator, AU4; crow's feet and
// the lines under the eyes from orbicularis oculi, AU6+7; the nasolabial fold from AU10 and
// AU12; lip lines from orbicularis oris, AU18, AU23 and AU24; the chin's from the mentalis,
// AU17; and the neck's from bowing the head). So they are found, not painted: the character's
// own rig is posed in each of those actions (kFoldPoses), and each skin vertex keeps the
// deepest compression any of them gave it (TensionMap) and the direction its creases ran in
// there (CreaseField, averaged in the doubled-angle form, weighted by compression squared).
// That places the lines by region on any character the rig drives, in the directions its own
// expressions fold it. CPU only, no GL: once per character, at the renderer's set-up.
#pragma once

#include <vector>

#include <glm/vec3.hpp>

#include "vagus/character.h"
#include "vagus/rig.h"

namespace vagus::gl {

// Per vertex of `character`: (q.x, q.y, depth). q is CreaseField's doubled-angle direction of
// compression at unit length (the lines run across it), depth 0..1 the deepest compression
// (0 off the skin and where no pose folds it). Poses `rig` through kFoldPoses and leaves it
// at the last of them: the caller poses it again before drawing.
std::vector<glm::vec3> habitual_folds(const Character& character, CharacterRig& rig);

}  // namespace vagus::gl
