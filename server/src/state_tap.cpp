#include "vagus/server/state_tap.h"

#include <cmath>
#include <cstdio>

namespace vagus::server {
namespace {

// Fixed six decimals: the same state gives the same text, and JSON has no NaN.
void number(std::string& out, double v) {
  if (!std::isfinite(v)) v = 0.0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  out += buf;
}

void key(std::string& out, const char* name) {
  out += '"';
  out += name;
  out += "\":";
}

void escaped(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  out += '"';
}

void triple(std::string& out, double a, double b, double c) {
  out += '[';
  number(out, a);
  out += ',';
  number(out, b);
  out += ',';
  number(out, c);
  out += ']';
}

}  // namespace

std::string state_json(const FaceState& s) {
  std::string out;
  out.reserve(1024);
  out += "{\"type\":\"state\",";
  key(out, "time");
  number(out, s.time);
  out += ',';
  key(out, "sympathetic");
  number(out, s.sympathetic);
  out += ',';
  key(out, "parasympathetic");
  number(out, s.parasympathetic);
  out += ",\"effectors\":{";
  for (int i = 0; i < kEffectorCount; ++i) {
    if (i) out += ',';
    key(out, kEffectorNames[i]);
    number(out, s.effectors[static_cast<Effector>(i)]);
  }
  out += "},";
  key(out, "pupilDiameterMm");
  number(out, s.pupilDiameterMm);
  out += ',';
  key(out, "luminance");
  number(out, s.luminance);
  out += ",\"actionUnits\":{";
  bool first = true;
  for (int au = 1; au <= kMaxActionUnit; ++au) {
    float l = s.actionUnits.left[au], r = s.actionUnits.right[au];
    if (l == 0.0f && r == 0.0f) continue;
    if (!first) out += ',';
    first = false;
    out += '"' + std::to_string(au) + "\":[";
    number(out, l);
    out += ',';
    number(out, r);
    out += ']';
  }
  out += "},\"gaze\":{";
  key(out, "target");
  triple(out, s.gazeTarget.x, s.gazeTarget.y, s.gazeTarget.z);
  out += ',';
  key(out, "leftEye");
  triple(out, s.leftEye.yaw, s.leftEye.pitch, s.leftEye.lidClosure);
  out += ',';
  key(out, "rightEye");
  triple(out, s.rightEye.yaw, s.rightEye.pitch, s.rightEye.lidClosure);
  out += "},";
  key(out, "head");
  triple(out, s.head.yaw, s.head.pitch, s.head.roll);
  out += ',';
  key(out, "blinkCount");
  out += std::to_string(s.blinkCount);
  out += ',';
  key(out, "character");
  escaped(out, s.character);
  out += '}';
  return out;
}

void StateTap::tick(double time, const FaceState& state) {
  if (maxRate_ > 0 && time - last_ < 1.0 / maxRate_ && time >= last_) return;
  last_ = time;
  std::string json = state_json(state);
  std::lock_guard lock(m_);
  json_.swap(json);
}

std::string StateTap::latest() const {
  std::lock_guard lock(m_);
  return json_;
}

}  // namespace vagus::server
