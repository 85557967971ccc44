// StateTap: the realizer's state as a compact JSON object for live viewers (the control
// panel's plot, WebSocket `state` channel). A TickSink on the clock thread that keeps the
// JSON of the latest tick, built at most `maxRate` times a second so a 60 Hz clock never
// pays for viewers that only want 20.
//
//   auto tap = std::make_shared<vagus::server::StateTap>();
//   daemon.add_tick_sink(tap);
//   std::string json = tap->latest();   // any thread; "{}" before the first tick
#pragma once

#include <mutex>
#include <string>

#include "vagus/face_state.h"
#include "vagus/server/daemon.h"

namespace vagus::server {

inline constexpr double kDefaultStateTapRate = 30.0;  // JSON snapshots per realizer second

// {"type":"state","time","sympathetic","parasympathetic","effectors":{skinTone, pupil,
//  scleraRedness, sweat, tearLine},"pupilDiameterMm","luminance","actionUnits":
//  {"12":[left,right],...} (non-zero only),"gaze":{"target":[x,y,z],"leftEye":[yaw,pitch,
//  lidClosure],"rightEye":[...]},"head":[yaw,pitch,roll],"blinkCount","character"}
std::string state_json(const FaceState& state);

class StateTap : public TickSink {
 public:
  explicit StateTap(double maxRate = kDefaultStateTapRate) : maxRate_(maxRate) {}
  void tick(double time, const FaceState& state) override;
  std::string latest() const;

 private:
  double maxRate_;
  double last_ = -1e300;
  mutable std::mutex m_;
  std::string json_ = "{}";
};

}  // namespace vagus::server
