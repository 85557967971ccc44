// What a character can show through the AU rig: the capabilities the realizer checks blocks
// against, and the report vagus-render --explain and vagus-character info print.
#include <cstdio>
#include <set>
#include <string>

#include "character/gltf_detail.h"
#include "vagus/character_pack.h"

namespace vagus {

namespace {

bool has_joint(const Character& c, const std::string& name) {
  for (const auto& j : c.joints)
    if (j.name == name) return true;
  return false;
}

bool eyes_fitted(const Character& c) {
  return c.leftEye.vertexCount > 0 && c.rightEye.vertexCount > 0;
}

// The head pose turns the skin above the neck (Deformer), so a character with skin has one.
bool head_moves(const Character& c) {
  return (c.skinVertexCount ? c.skinVertexCount : c.seam_first()) > 0;
}

// Whether a term moves anything on this character.
bool reaches(const Character& c, const RigTerm& t) {
  switch (t.channel) {
    case RigChannel::Morph: return c.find_expression(t.target) >= 0;
    case RigChannel::Joint: return has_joint(c, t.target);
    case RigChannel::HeadYaw:
    case RigChannel::HeadPitch:
    case RigChannel::HeadRoll: return head_moves(c);
    case RigChannel::EyeYaw:
    case RigChannel::EyePitch: return eyes_fitted(c);
  }
  return false;
}

// The character's own name for a shape the mapping names: find_expression also finds the
// other spelling of a side (eyeBlink_L for eyeBlinkLeft), and the report lists the character's.
std::string shape_name(const Character& c, const std::string& target) {
  const int i = c.find_expression(target);
  return i >= 0 ? c.expressions[static_cast<std::size_t>(i)].name : target;
}

const char* channel_text(RigChannel ch) {
  switch (ch) {
    case RigChannel::Morph: return "morph";
    case RigChannel::Joint: return "joint";
    case RigChannel::HeadYaw: return "head yaw";
    case RigChannel::HeadPitch: return "head pitch";
    case RigChannel::HeadRoll: return "head roll";
    case RigChannel::EyeYaw: return "eye yaw";
    case RigChannel::EyePitch: return "eye pitch";
  }
  return "?";
}

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

}  // namespace

CharacterCapabilities character_capabilities(const Character& c, const AuMapping& mapping) {
  CharacterCapabilities caps;
  caps.character = c.name;
  caps.hasEyes = eyes_fitted(c);
  caps.hasHeadMotion = head_moves(c);
  for (const auto& au : mapping.actionUnits) {
    if (au.actionUnit <= 0 || au.actionUnit > kMaxActionUnit) continue;
    caps.names[au.actionUnit] = au.name;
    for (const auto* terms : {&au.left, &au.right, &au.both})
      for (const auto& t : *terms)
        if (reaches(c, t)) caps.drives[au.actionUnit] = true;
  }
  return caps;
}

std::string explain_character(const Character& c, const AuMapping& mapping) {
  std::string out;
  out += "name: " + c.name + "\nsource: " + c.source + "\n";
  out += format("parts: %zu\n", c.submeshes.size());
  for (const auto& s : c.submeshes) {
    const bool valid = s.material >= 0 && static_cast<std::size_t>(s.material) < c.materials.size();
    const Material* m = valid ? &c.materials[static_cast<std::size_t>(s.material)] : nullptr;
    out += format("  %-24s %-14s %6u triangles, material %s%s\n", s.name.c_str(),
                  m ? gltf_detail::kind_name(m->kind) : "?", s.indexCount / 3,
                  m ? m->name.c_str() : "?", m && m->baseColourMap.present() ? " (textured)" : "");
  }
  if (eyes_fitted(c))
    out += format("eyes: fitted, left centre (%.4f, %.4f, %.4f) r %.4f, right centre (%.4f, %.4f, "
                  "%.4f) r %.4f\n",
                  c.leftEye.centre.x, c.leftEye.centre.y, c.leftEye.centre.z, c.leftEye.radius,
                  c.rightEye.centre.x, c.rightEye.centre.y, c.rightEye.centre.z, c.rightEye.radius);
  else
    out += "eyes: not fitted (no Sclera part): gaze and AU61-64 turn nothing\n";
  out += format("head motion: %s\n", head_moves(c) ? "yes (head pose turns the skin above the neck)"
                                                   : "no (no skin)");
  out += format("morph targets: %zu, joints: %zu, identity modes: %zu\n", c.expressions.size(),
                c.joints.size(), c.identities.size());

  const CharacterCapabilities caps = character_capabilities(c, mapping);
  int driven = 0;
  for (int au = 1; au <= kMaxActionUnit; ++au) driven += caps.drives[au] ? 1 : 0;
  out += format("rig: %s (%s), %d of %d action units driven\n", mapping.name.c_str(),
                mapping.source.empty() ? "inline" : mapping.source.c_str(), driven,
                mapping.covered_action_units());
  std::set<std::string> reached;
  std::string missingAus;
  for (const auto& au : mapping.actionUnits) {
    std::string hit, miss;
    std::set<std::string> seen;  // left and right terms often name one target
    for (const auto* terms : {&au.left, &au.right, &au.both})
      for (const auto& t : *terms) {
        const bool ok = reaches(c, t);
        std::string label = t.channel == RigChannel::Morph || t.channel == RigChannel::Joint
                                ? std::string(t.channel == RigChannel::Joint ? "joint " : "") + t.target
                                : std::string(channel_text(t.channel));
        if (ok) {
          if (t.channel == RigChannel::Morph) reached.insert(shape_name(c, t.target));
          if (seen.insert(label).second) hit += (hit.empty() ? " " : ", ") + label;
        } else if (!t.optional) {
          miss += (miss.empty() ? " " : ", ") + label;
        }
      }
    out += format("  AU%-3d %-26s", au.actionUnit, au.name.c_str());
    out += caps.drives[au.actionUnit] ? "->" + hit : " NOT DRIVEN";
    if (!miss.empty()) out += " | missing:" + miss;
    out += "\n";
    if (!caps.drives[au.actionUnit])
      missingAus += (missingAus.empty() ? " " : ", ") + format("AU%d", au.actionUnit);
  }
  std::string lids;
  for (const auto* terms : {&mapping.lidClosureLeft, &mapping.lidClosureRight})
    for (const auto& t : *terms) {
      const bool ok = reaches(c, t);
      if (ok && t.channel == RigChannel::Morph) reached.insert(shape_name(c, t.target));
      lids += " " + t.target + (ok ? "" : "(missing)");
    }
  out += "  lid closure (blinks):" + (lids.empty() ? std::string(" none") : lids) + "\n";
  for (const auto* g : {&mapping.gazeLidsLeft, &mapping.gazeLidsRight})
    for (const auto* name : {&g->up, &g->down, &g->in, &g->out})
      if (!name->empty() && c.find_expression(*name) >= 0) reached.insert(shape_name(c, *name));
  out += "action units not driven:" + (missingAus.empty() ? std::string(" none") : missingAus) + "\n";
  std::string unreached;
  for (const auto& e : c.expressions)
    if (!reached.count(e.name)) unreached += " " + e.name;
  out += "targets no AU drives:" + (unreached.empty() ? std::string(" none") : unreached) + "\n";
  return out;
}

}  // namespace vagus
