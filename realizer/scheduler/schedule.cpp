// Resolves every sync point of a BML block to a global time.
//
// Each behaviour's own time attributes are directed constraints: `stroke="b1:end+0.5"` places
// this behaviour's stroke after b1, never the other way round. <synchronize> groups are
// undirected: the group's time comes from whichever member is known first (a number, another
// block, a member whose behaviour is already placed or whose own attribute fixes it); when no
// member is known, the first member (document order) that can be placed by itself leads.
// <before>/<after> are checked once everything is placed: a violating behaviour that nothing
// else constrains is moved onto its anchor, any other violation drops the member. Sync points
// that nothing fixes take the behaviour's default proportions (layout.cpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <unordered_map>

#include "vagus/scheduler.h"

namespace vagus {

namespace {

using bml::BehaviourType;
using bml::Warning;
using bml::WarningType;

// A point on the timeline: the time of sync point `sync` of behaviour `beh`, plus `offset`;
// or a fixed global time when beh < 0.
struct Term {
  int beh = -1;
  int sync = -1;
  double offset = 0.0;
  double fixed = 0.0;
  bool is_fixed() const { return beh < 0; }
};

struct Spec {
  int sync = 0;  // the constrained sync point of the owning behaviour
  Term source;   // its time
};

struct Group {  // <synchronize>: every member's point coincides
  int constraint = -1;
  std::vector<Term> members;
};

struct Order {  // <before>/<after>: every member lies before/after the anchor
  int constraint = -1;
  bool before = true;
  Term anchor;
  std::vector<Term> members;
};

struct Work {
  const bml::Behaviour* src = nullptr;
  SyncLayout layout;
  std::vector<Spec> specs;   // from the behaviour's own attributes
  std::vector<Spec> extra;   // placements made to satisfy <before>/<after>
  std::vector<std::optional<double>> t;
  bool resolved = false;
  bool dropped = false;
  bool inGroup = false;
  std::optional<double> arrival;  // gaze: predicted seconds from start to ready
  // Synthesised speech: seconds of each sync point from start, fixed by the audio (not
  // stretched by the author's constraints). Empty for every other behaviour.
  std::vector<double> rigid;
};

int sync_index(const SyncLayout& layout, std::string_view name) {
  for (std::size_t i = 0; i < layout.syncs.size(); ++i)
    if (layout.syncs[i].first == name) return static_cast<int>(i);
  return -1;
}

std::string sync_name(const bml::SyncRef& ref) {
  if (ref.index >= 2 && ref.sync.find(':') == std::string::npos)
    return ref.sync + ":" + std::to_string(ref.index);
  return ref.sync;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

// The data behind vg:emotion, vg:appraisal and vg:animation: the context's, or the built-in
// files read once per process.
struct Resources {
  const ExpressionLibrary* expressions = nullptr;
  const AppraisalTable* appraisal = nullptr;  // null: the table could not be read
  std::string appraisalProblem;               // why, when null
  const ClipLibrary* clips = nullptr;
};

Resources resources_of(const ScheduleContext& ctx) {
  Resources r;
  if (ctx.expressions) {
    r.expressions = ctx.expressions;
  } else {
    static const ExpressionLibrary builtin = ExpressionLibrary::with_builtin();
    r.expressions = &builtin;
  }
  if (ctx.clips) {
    r.clips = ctx.clips;
  } else {
    static const ClipLibrary builtin = ClipLibrary::with_builtin();
    r.clips = &builtin;
  }
  if (ctx.appraisal) {
    r.appraisal = ctx.appraisal;
  } else {
    static const AppraisalTable::Loaded builtin = AppraisalTable::builtin();
    if (builtin.table) {
      r.appraisal = &*builtin.table;
    } else {
      r.appraisalProblem = "the appraisal table could not be read";
      if (!builtin.issues.empty()) r.appraisalProblem += ": " + builtin.issues.front().to_string();
    }
  }
  return r;
}

// What schedule_block works out before resolving times: per behaviour of the (expanded)
// block, a layout replacing the default and the animation request.
struct Extras {
  std::vector<std::optional<SyncLayout>> layouts;
  std::vector<std::optional<AnimationRequest>> animations;
  std::vector<int> repeats;
  std::vector<std::string> expandedFrom;
  std::vector<bool> unsupported;  // already answered (CANNOT_CREATE_BEHAVIOR) in `warnings`
  // Synthesised speech and, per sync point of its layout, the exact offset from its start.
  std::vector<std::shared_ptr<const speech::SpeechUtterance>> utterances;
  std::vector<std::vector<double>> offsets;
  std::vector<Warning> warnings;
};

class Scheduler {
 public:
  Scheduler(const bml::Block& block, const ScheduleContext& ctx, const Resources& res,
            Extras extras)
      : block_(block), ctx_(ctx), res_(res), extras_(std::move(extras)) {}

  ScheduleResult run() {
    ScheduleResult result;
    result.block.id = block_.id;
    result.block.characterId = block_.characterId;
    result.block.composition = block_.composition;
    result.block.start = ctx_.blockStart;

    for (auto& w : extras_.warnings) result.warnings.push_back(std::move(w));
    prepare(result);
    solve();
    for (auto& w : runWarnings_) result.warnings.push_back(std::move(w));
    for (std::size_t i = 0; i < work_.size(); ++i) {
      if (!work_[i].dropped) continue;
      if (work_[i].src->required) {
        result.failed = true;
        result.warnings.push_back({block_.id, WarningType::ImpossibleToSchedule,
                                   "required behaviour '" + work_[i].src->id +
                                       "' cannot be scheduled: block not performed"});
      }
    }
    for (std::size_t c = 0; c < block_.constraints.size(); ++c) {
      if (block_.constraints[c].required && constraintFailed_[c]) {
        result.failed = true;
        result.warnings.push_back({block_.id, WarningType::ImpossibleToSchedule,
                                   "required constraint '" + block_.constraints[c].id +
                                       "' cannot be satisfied: block not performed"});
      }
    }
    if (result.failed) {
      result.block.end = ctx_.blockStart;
      return result;
    }
    finish(result);
    return result;
  }

 private:
  std::string wid(const Work& w) const { return block_.id + ":" + w.src->id; }

  void force_drop(int b, WarningType type, std::string why, std::vector<Warning>* sink = nullptr) {
    Work& w = work_[b];
    if (w.dropped) return;
    w.dropped = true;
    forced_[b] = true;
    (sink ? *sink : forcedWarnings_).push_back({wid(w), type, std::move(why) + ": behaviour dropped"});
  }

  // Turns a time value into a Term. Returns false (with `why`) when it names something missing.
  bool term_of(const bml::TimeValue& v, Term& out, std::string& why) {
    if (v.seconds) {
      out = Term{};
      out.fixed = ctx_.blockStart + *v.seconds;
      return true;
    }
    if (!v.ref) {
      why = "empty time value";
      return false;
    }
    const bml::SyncRef& r = *v.ref;
    const std::string sync = sync_name(r);
    if (!r.block.empty() && r.block != block_.id) {
      std::optional<double> t;
      if (ctx_.external) t = ctx_.external(r.block, r.behaviour, sync);
      if (!t) {
        why = "references unknown sync point " + r.block + ":" + r.behaviour + ":" + sync;
        return false;
      }
      out = Term{};
      out.fixed = *t + r.offset;
      return true;
    }
    auto it = index_.find(r.behaviour);
    if (it == index_.end()) {
      why = "references missing behaviour '" + r.behaviour + "'";
      return false;
    }
    const int s = sync_index(work_[it->second].layout, sync);
    if (s < 0) {
      why = "behaviour '" + r.behaviour + "' has no sync point '" + sync + "'";
      return false;
    }
    out = Term{it->second, s, r.offset, 0.0};
    return true;
  }

  bool target_known(const std::string& name) const {
    if (name == "camera") return true;
    for (const auto& [n, p] : blockTargets_)
      if (n == name) return true;
    return ctx_.targets && ctx_.targets(name).has_value();
  }

  void prepare(ScheduleResult& result) {
    const auto& bs = block_.behaviours;
    work_.resize(bs.size());
    forced_.assign(bs.size(), false);
    constraintFailed_.assign(block_.constraints.size(), false);
    for (std::size_t i = 0; i < bs.size(); ++i) {
      work_[i].src = &bs[i];
      if (i < extras_.layouts.size() && extras_.layouts[i]) {
        work_[i].layout = *extras_.layouts[i];
      } else {
        work_[i].layout = default_layout(bs[i]);
      }
      if (i < extras_.offsets.size()) work_[i].rigid = extras_.offsets[i];
      if (!bs[i].id.empty()) index_.emplace(bs[i].id, static_cast<int>(i));
      if (bs[i].type == BehaviourType::Target) {
        auto& a = bs[i].attributes;
        auto name = a.count("name") ? a.at("name") : bs[i].id;
        Vec3f p = parse_position(bs[i]);
        blockTargets_.emplace_back(name, p);
      }
    }
    result.targets = blockTargets_;
    for (std::size_t i = 0; i < bs.size(); ++i) predict_gaze(static_cast<int>(i));
    for (std::size_t i = 0; i < bs.size(); ++i) {
      const int b = static_cast<int>(i);
      Work& w = work_[i];
      for (const auto& ts : bs[i].timing) {
        const int s = sync_index(w.layout, ts.sync);
        if (s < 0) {
          force_drop(b, WarningType::ImpossibleToSchedule,
                     std::string(bml::behaviour_type_name(bs[i].type)) + " has no sync point '" +
                         ts.sync + "'");
          break;
        }
        Term term;
        std::string why;
        if (!term_of(ts.value, term, why)) {
          force_drop(b, WarningType::ImpossibleToSchedule, ts.sync + " " + why);
          break;
        }
        w.specs.push_back({s, term});
      }
      if (w.dropped) continue;
      if (bs[i].type == BehaviourType::Gaze || bs[i].type == BehaviourType::GazeShift ||
          bs[i].type == BehaviourType::HeadDirectionShift) {
        auto it = bs[i].attributes.find("target");
        if (it != bs[i].attributes.end() && !target_known(it->second)) {
          force_drop(b, WarningType::NoSuchTarget, "unknown target '" + it->second + "'");
        } else if (it == bs[i].attributes.end() && bs[i].type != BehaviourType::HeadDirectionShift) {
          force_drop(b, WarningType::NoSuchTarget, "no target given");
        }
      }
    }
    for (std::size_t c = 0; c < block_.constraints.size(); ++c) {
      const auto& con = block_.constraints[c];
      auto convert = [&](const bml::TimeValue& v, std::vector<Term>& into) {
        Term t;
        std::string why;
        if (term_of(v, t, why)) {
          into.push_back(t);
        } else {
          constraintFailed_[c] = true;
          forcedWarnings_.push_back({block_.id + ":" + con.id, WarningType::ImpossibleToSchedule,
                                     "constraint member " + why + ": member ignored"});
        }
      };
      if (con.kind == bml::Constraint::Kind::Synchronize) {
        Group g;
        g.constraint = static_cast<int>(c);
        if (con.anchor) convert(*con.anchor, g.members);
        for (const auto& m : con.members) convert(m, g.members);
        for (const auto& m : g.members)
          if (!m.is_fixed()) work_[m.beh].inGroup = true;
        if (g.members.size() >= 2) groups_.push_back(std::move(g));
      } else {
        Order o;
        o.constraint = static_cast<int>(c);
        o.before = con.kind == bml::Constraint::Kind::Before;
        std::vector<Term> anchor;
        if (con.anchor) convert(*con.anchor, anchor);
        for (const auto& m : con.members) convert(m, o.members);
        if (anchor.empty()) {
          if (!con.anchor) {
            constraintFailed_[c] = true;
            forcedWarnings_.push_back({block_.id + ":" + con.id, WarningType::ImpossibleToSchedule,
                                       "before/after without ref: constraint ignored"});
          }
          continue;
        }
        o.anchor = anchor.front();
        orders_.push_back(std::move(o));
      }
    }
    index_constraints();
  }

  // Which group members and orders each behaviour takes part in, so that placing or dropping
  // one behaviour looks at its own constraints only, not at every constraint of the block.
  void index_constraints() {
    memberships_.assign(work_.size(), {});
    ordersOf_.assign(work_.size(), {});
    groupFixed_.assign(groups_.size(), std::nullopt);
    for (std::size_t g = 0; g < groups_.size(); ++g)
      for (const auto& m : groups_[g].members)
        if (m.is_fixed()) {
          groupFixed_[g] = m.fixed;
          break;
        }
    for (std::size_t g = 0; g < groups_.size(); ++g)
      for (std::size_t m = 0; m < groups_[g].members.size(); ++m)
        if (!groups_[g].members[m].is_fixed())
          memberships_[groups_[g].members[m].beh].push_back({static_cast<int>(g), static_cast<int>(m)});
    for (std::size_t o = 0; o < orders_.size(); ++o) {
      auto involve = [&](const Term& t) {
        if (t.is_fixed()) return;
        auto& list = ordersOf_[t.beh];
        if (list.empty() || list.back() != static_cast<int>(o)) list.push_back(static_cast<int>(o));
      };
      involve(orders_[o].anchor);
      for (const auto& m : orders_[o].members) involve(m);
    }
  }

  std::optional<Vec3f> target_position(const std::string& name) const {
    if (name == "camera") return kCameraTarget;
    for (const auto& [n, p] : blockTargets_)
      if (n == name) return p;
    if (ctx_.targets) return ctx_.targets(name);
    return std::nullopt;
  }

  // Gaze `ready` and gazeShift `end` default to the predicted arrival of the eyes (and head,
  // with its influence) from where they fixate when the block is scheduled, or from the target
  // of the block's previous gazeShift (document order).
  void predict_gaze(int b) {
    Work& w = work_[b];
    const bml::Behaviour& src = *w.src;
    if (src.type != BehaviourType::Gaze && src.type != BehaviourType::GazeShift) return;
    auto it = src.attributes.find("target");
    if (it == src.attributes.end()) return;
    const std::optional<Vec3f> to = target_position(it->second);
    if (!to) return;
    OculomotorOptions options = ctx_.oculomotor;
    if (auto speed = src.attributes.find("vg:eyeSpeed"); speed != src.attributes.end())
      options.eyeSpeed = std::strtof(speed->second.c_str(), nullptr);
    const double arrival = predicted_gaze_arrival(gazeCursor_, *to, influence_of(src), options);
    w.arrival = arrival;
    // A gazeShift moves the resting gaze: later gazes of the block start from its target.
    if (src.type == BehaviourType::GazeShift) gazeCursor_ = *to;
    if (src.type == BehaviourType::GazeShift) {
      w.layout.duration = arrival;
    } else {
      // ready at the arrival, never after relax.
      const int ready = sync_index(w.layout, "ready"), relax = sync_index(w.layout, "relax");
      const double relaxAt = w.layout.syncs[relax].second * w.layout.duration;
      w.layout.syncs[ready].second = std::min(arrival, relaxAt) / w.layout.duration;
    }
  }

  static GazeInfluence influence_of(const bml::Behaviour& b) {
    auto it = b.attributes.find("influence");
    if (it == b.attributes.end()) return GazeInfluence::Eyes;
    const std::string& v = it->second;
    return v == "HEAD" ? GazeInfluence::Head
           : v == "NECK" ? GazeInfluence::Neck
           : v == "SHOULDER" ? GazeInfluence::Shoulder
           : v == "WAIST" ? GazeInfluence::Waist
           : v == "WHOLE" ? GazeInfluence::Whole
                          : GazeInfluence::Eyes;
  }

  static Vec3f parse_position(const bml::Behaviour& b) {
    Vec3f p;
    auto num = [&](const char* key, float& into) {
      auto it = b.attributes.find(key);
      if (it != b.attributes.end()) into = std::strtof(it->second.c_str(), nullptr);
    };
    auto it = b.attributes.find("position");
    if (it != b.attributes.end()) {
      std::sscanf(it->second.c_str(), "%f %f %f", &p.x, &p.y, &p.z);
    }
    num("x", p.x);
    num("y", p.y);
    num("z", p.z);
    return p;
  }

  // --- resolution -------------------------------------------------------------------------

  std::optional<double> point(const Term& t) const {
    if (t.is_fixed()) return t.fixed;
    const Work& w = work_[t.beh];
    if (w.dropped || !w.resolved || !w.t[t.sync]) return std::nullopt;
    return *w.t[t.sync] + t.offset;
  }

  // Time of a spec's source if it can be computed now (self-references excluded).
  std::optional<double> spec_value(int owner, const Spec& s) const {
    if (s.source.is_fixed()) return s.source.fixed;
    if (s.source.beh == owner) return std::nullopt;
    return point(s.source);
  }

  std::optional<double> group_time(int gi) const {
    const Group& g = groups_[gi];
    // The first fixed member, else the first placed one (kept up to date by place()), so
    // that a large group is not scanned again at every placement.
    if (groupFixed_[gi]) return groupFixed_[gi];
    if (firstPlaced_[gi] < g.members.size()) return point(g.members[firstPlaced_[gi]]);
    // A member whose own attribute fixes the sync point leads the group.
    for (const auto& m : g.members) {
      if (m.is_fixed() || work_[m.beh].dropped) continue;
      for (const auto* list : {&work_[m.beh].specs, &work_[m.beh].extra})
        for (const auto& s : *list)
          if (s.sync == m.sync)
            if (auto v = spec_value(m.beh, s)) return *v + m.offset;
    }
    return std::nullopt;
  }

  void drop(int b, const std::string& why) {
    Work& w = work_[b];
    w.dropped = true;
    runWarnings_.push_back({wid(w), WarningType::ImpossibleToSchedule, why + ": behaviour dropped"});
    for (const auto& [g, m] : memberships_[b]) runConstraintFailed_[groups_[g].constraint] = true;
    for (int o : ordersOf_[b]) runConstraintFailed_[orders_[o].constraint] = true;
  }

  // Fills every unknown sync point from the known ones with the default proportions.
  void fill(Work& w) const {
    const auto& L = w.layout;
    const std::size_t n = L.syncs.size();
    bool any = false;
    for (const auto& v : w.t) any = any || v.has_value();
    if (!any) w.t[0] = ctx_.blockStart;
    for (std::size_t i = 0; i < n; ++i) {
      if (w.t[i]) continue;
      int lo = -1, hi = -1;
      for (int j = static_cast<int>(i) - 1; j >= 0; --j)
        if (w.t[j]) { lo = j; break; }
      for (std::size_t j = i + 1; j < n; ++j)
        if (w.t[j]) { hi = static_cast<int>(j); break; }
      const double p = L.syncs[i].second;
      if (lo >= 0 && hi >= 0) {
        const double plo = L.syncs[lo].second, phi = L.syncs[hi].second;
        const double f = phi > plo ? (p - plo) / (phi - plo) : 0.0;
        w.t[i] = *w.t[lo] + f * (*w.t[hi] - *w.t[lo]);
      } else if (lo >= 0) {
        w.t[i] = *w.t[lo] + (p - L.syncs[lo].second) * L.duration;
      } else {
        w.t[i] = *w.t[hi] - (L.syncs[hi].second - p) * L.duration;
      }
    }
  }

  // Places behaviour b from its specs and the groups it belongs to; false when impossible.
  void place(int b) {
    Work& w = work_[b];
    const std::size_t n = w.layout.syncs.size();
    w.t.assign(n, std::nullopt);
    std::string conflict;
    auto set = [&](int s, double v, const char* why) {
      if (w.t[s] && std::abs(*w.t[s] - v) > kSyncTolerance) {
        if (conflict.empty())
          conflict = "conflicting times for " + w.layout.syncs[s].first + " (" + fmt(*w.t[s]) +
                     " and " + fmt(v) + " s, " + why + ")";
        return;
      }
      w.t[s] = v;
    };
    std::vector<const Spec*> selfRefs;
    for (const auto* list : {&w.specs, &w.extra})
      for (const auto& s : *list) {
        if (!s.source.is_fixed() && s.source.beh == b) {
          selfRefs.push_back(&s);
        } else if (auto v = spec_value(b, s)) {
          set(s.sync, *v, "attribute");
        }
      }
    for (const auto& [g, m] : memberships_[b]) {
      const Term& member = groups_[g].members[m];
      if (auto gt = group_time(g)) set(member.sync, *gt - member.offset, "synchronize");
    }
    // References to the behaviour's own sync points: propagate, fixing a source from the
    // defaults when nothing else does.
    while (!selfRefs.empty()) {
      bool progress = false;
      for (auto it = selfRefs.begin(); it != selfRefs.end();) {
        const Spec& s = **it;
        if (w.t[s.source.sync]) {
          set(s.sync, *w.t[s.source.sync] + s.source.offset, "attribute");
          it = selfRefs.erase(it);
          progress = true;
        } else {
          ++it;
        }
      }
      if (!progress) {
        Work probe = w;
        fill(probe);
        const int src = selfRefs.front()->source.sync;
        w.t[src] = probe.t[src];
      }
    }
    if (!conflict.empty()) {
      drop(b, conflict);
      return;
    }
    if (!w.rigid.empty()) place_rigid(b);
    const int readyIndex = w.arrival && w.src->type == BehaviourType::Gaze
                               ? sync_index(w.layout, "ready") : -1;
    const bool readyOpen = readyIndex >= 0 && !w.t[readyIndex];
    fill(w);
    if (readyOpen) {
      // Interpolation would scale the arrival with the author's span: the eyes do not.
      const int relax = sync_index(w.layout, "relax");
      w.t[readyIndex] = std::clamp(*w.t[0] + *w.arrival, *w.t[0], *w.t[relax]);
    }
    for (std::size_t i = 1; i < n; ++i) {
      if (*w.t[i] < *w.t[i - 1] - kSyncTolerance) {
        drop(b, "sync points out of order: " + w.layout.syncs[i - 1].first + " at " +
                    fmt(*w.t[i - 1]) + " s after " + w.layout.syncs[i].first + " at " +
                    fmt(*w.t[i]) + " s");
        return;
      }
    }
    if (*w.t[0] < ctx_.blockStart - kSyncTolerance) {
      drop(b, "starts " + fmt(ctx_.blockStart - *w.t[0]) + " s before the block start");
      return;
    }
    w.resolved = true;
    for (const auto& [g, m] : memberships_[b])
      firstPlaced_[g] = std::min(firstPlaced_[g], static_cast<std::size_t>(m));
  }

  bool waits_on_group(int b) const {
    for (const auto& [g, m] : memberships_[b])
      if (!group_time(g)) return true;
    return false;
  }

  // One resolution of the whole block with the current forced drops and extra placements.
  void resolve_all() {
    runWarnings_.clear();
    runConstraintFailed_.assign(block_.constraints.size(), false);
    firstPlaced_.assign(groups_.size(), std::numeric_limits<std::size_t>::max());
    for (std::size_t i = 0; i < work_.size(); ++i) {
      work_[i].resolved = false;
      work_[i].dropped = forced_[i];
      work_[i].t.clear();
    }
    const int n = static_cast<int>(work_.size());
    for (;;) {
      bool progress = false;
      bool blockedOnGroup = false;
      for (int b = 0; b < n; ++b) {
        Work& w = work_[b];
        if (w.resolved || w.dropped) continue;
        bool ready = true;
        int droppedDep = -1;
        for (const auto* list : {&w.specs, &w.extra})
          for (const auto& s : *list) {
            if (s.source.is_fixed() || s.source.beh == b) continue;
            const Work& d = work_[s.source.beh];
            if (d.dropped) droppedDep = s.source.beh;
            else if (!d.resolved) ready = false;
          }
        if (droppedDep >= 0) {
          drop(b, "depends on dropped behaviour '" + work_[droppedDep].src->id + "'");
          progress = true;
          continue;
        }
        if (!ready) continue;
        if (waits_on_group(b)) {
          blockedOnGroup = true;
          continue;
        }
        place(b);
        progress = true;
      }
      if (progress) continue;
      if (!blockedOnGroup) break;
      // Nothing fixes the pending groups: the first behaviour that can otherwise be placed
      // leads them with its own defaults.
      bool led = false;
      for (int b = 0; b < n && !led; ++b) {
        Work& w = work_[b];
        if (w.resolved || w.dropped) continue;
        bool ready = true;
        for (const auto* list : {&w.specs, &w.extra})
          for (const auto& s : *list)
            if (!s.source.is_fixed() && s.source.beh != b && !work_[s.source.beh].resolved)
              ready = false;
        if (!ready) continue;
        place(b);
        led = true;
      }
      if (!led) break;
    }
    for (int b = 0; b < n; ++b)
      if (!work_[b].resolved && !work_[b].dropped)
        drop(b, "cyclic references between behaviours");
  }

  bool floating(int b) const {
    const Work& w = work_[b];
    return w.specs.empty() && w.extra.empty() && !w.inGroup;
  }

  void solve() {
    // Each round either settles, adds one placement to a behaviour that had none, or drops
    // one behaviour: bounded by twice the number of behaviours.
    const std::size_t maxRounds = 2 * work_.size() + 2;
    for (std::size_t round = 0;; ++round) {
      resolve_all();
      // Past the bound only drops remain, and each drop removes a behaviour for good.
      if (!fix_one_violation(round >= maxRounds)) break;
    }
    for (std::size_t c = 0; c < constraintFailed_.size(); ++c)
      constraintFailed_[c] = constraintFailed_[c] || runConstraintFailed_[c];
    // Forced warnings first: they were found before any placement.
    std::vector<Warning> all = std::move(forcedWarnings_);
    for (auto& w : runWarnings_) all.push_back(std::move(w));
    runWarnings_ = std::move(all);
  }

  // Finds the first unsatisfied synchronize/before/after; repairs or drops. False when none.
  bool fix_one_violation(bool lastRound) {
    for (const auto& g : groups_) {
      std::optional<double> t0;
      for (const auto& m : g.members) {
        auto p = point(m);
        if (!p) continue;
        if (!t0) { t0 = p; continue; }
        if (std::abs(*p - *t0) > kSyncTolerance && !m.is_fixed()) {
          constraintFailed_[g.constraint] = true;
          force_drop(m.beh, WarningType::ImpossibleToSchedule,
                     "cannot synchronize with constraint '" + block_.constraints[g.constraint].id + "'");
          return true;
        }
      }
    }
    for (const auto& o : orders_) {
      auto a = point(o.anchor);
      if (!a) continue;
      for (const auto& m : o.members) {
        auto p = point(m);
        if (!p) continue;
        const bool ok = o.before ? *p <= *a + kSyncTolerance : *p >= *a - kSyncTolerance;
        if (ok) continue;
        if (!lastRound && !m.is_fixed() && floating(m.beh)) {
          work_[m.beh].extra.push_back({m.sync, Term{-1, -1, 0.0, *a - m.offset}});
          return true;
        }
        if (!lastRound && !o.anchor.is_fixed() && floating(o.anchor.beh)) {
          work_[o.anchor.beh].extra.push_back({o.anchor.sync, Term{-1, -1, 0.0, *p - o.anchor.offset}});
          return true;
        }
        constraintFailed_[o.constraint] = true;
        const std::string& cid = block_.constraints[o.constraint].id;
        if (m.is_fixed()) {
          if (o.anchor.is_fixed()) return false;  // two numbers: nothing to drop
          force_drop(o.anchor.beh, WarningType::ImpossibleToSchedule,
                     std::string("violates constraint '") + cid + "' (" + (o.before ? "before" : "after") + ")");
        } else {
          force_drop(m.beh, WarningType::ImpossibleToSchedule,
                     std::string("violates constraint '") + cid + "' (" + (o.before ? "before" : "after") + ")");
        }
        return true;
      }
    }
    return false;
  }

  // Synthesised speech keeps its audio timing: the first constrained sync point (in sync
  // order; none: start at the block start) places the utterance, every other sync point sits
  // at its mark. A constraint on another sync point that the audio does not meet is reported
  // and the audio timing kept: speech is not time-stretched.
  void place_rigid(int b) {
    Work& w = work_[b];
    const std::size_t n = w.t.size();
    std::size_t anchor = 0;
    while (anchor < n && !w.t[anchor]) ++anchor;
    if (anchor == n) {
      anchor = 0;
      w.t[0] = ctx_.blockStart;
    }
    const double start = *w.t[anchor] - w.rigid[anchor];
    for (std::size_t i = 0; i < n; ++i) {
      const double at = start + w.rigid[i];
      if (w.t[i] && std::abs(*w.t[i] - at) > kSyncTolerance) {
        runWarnings_.push_back(
            {wid(w), WarningType::ImpossibleToSchedule,
             "speech is not time-stretched: " + w.layout.syncs[i].first + " asked at " +
                 fmt(*w.t[i] - ctx_.blockStart) + " s, the audio puts it at " +
                 fmt(at - ctx_.blockStart) + " s (placed by " + w.layout.syncs[anchor].first +
                 "): audio timing kept"});
      }
      w.t[i] = at;
    }
  }

  // --- result -----------------------------------------------------------------------------

  void finish(ScheduleResult& result) {
    TimedBlock& tb = result.block;
    tb.end = ctx_.blockStart;
    for (std::size_t i = 0; i < work_.size(); ++i) {
      Work& w = work_[i];
      if (w.dropped) continue;
      TimedBehaviour out;
      out.source = *w.src;
      if (i < extras_.animations.size()) {
        out.animation = extras_.animations[i];
        out.repeat = extras_.repeats[i];
        out.expandedFrom = extras_.expandedFrom[i];
        if (extras_.unsupported[i]) out.supported = false;
      }
      if (i < extras_.utterances.size()) out.utterance = extras_.utterances[i];
      for (std::size_t s = 0; s < w.layout.syncs.size(); ++s)
        out.syncs.push_back({w.layout.syncs[s].first, *w.t[s]});
      check_support(out, result.warnings);
      tb.end = std::max(tb.end, out.end());
      tb.behaviours.push_back(std::move(out));
    }
  }

  void check_support(TimedBehaviour& b, std::vector<Warning>& warnings) const {
    const std::string id = block_.id + ":" + b.id();
    const auto& a = b.source.attributes;
    auto attr = [&](const char* k) -> std::string {
      auto it = a.find(k);
      return it == a.end() ? std::string() : it->second;
    };
    const char* name = bml::behaviour_type_name(b.source.type);
    switch (b.source.type) {
      case BehaviourType::Gesture:
      case BehaviourType::Pointing:
      case BehaviourType::Posture:
      case BehaviourType::PostureShift:
      case BehaviourType::Locomotion:
        if (ctx_.headOnly) {
          b.supported = false;
          warnings.push_back({id, WarningType::BehaviourTypeNotSupported,
                              std::string(name) + " needs a body; the character has only a head "
                              "(timed, no motion)"});
        }
        break;
      case BehaviourType::Gaze:
      case BehaviourType::GazeShift: {
        const std::string inf = attr("influence");
        if (ctx_.headOnly && (inf == "SHOULDER" || inf == "WAIST" || inf == "WHOLE")) {
          warnings.push_back({id, WarningType::BehaviourTypeNotSupported,
                              "gaze influence " + inf + " realized with eyes, head and neck only"});
        }
        break;
      }
      case BehaviourType::Appraisal:
        // The anchor of its expansion: its own feedback, no effect of its own.
        if (!res_.appraisal) {
          b.supported = false;
          warnings.push_back({id, WarningType::CannotCreateBehaviour,
                              res_.appraisalProblem + " (timed, no effect)"});
        }
        break;
      case BehaviourType::Animation:
        if (!b.animation) b.supported = false;  // answered when the clip was looked up
        break;
      case BehaviourType::FaceLexeme:
      case BehaviourType::Face:
      case BehaviourType::FaceShift: {
        const std::string lex = attr("lexeme");
        if (lex.size() > 3 && lex.compare(0, 3, "VG:") == 0) {
          // A bundle of the expression library played as a face lexeme.
          std::string reason;
          const ExpressionBundle* bundle = res_.expressions->find(lex.substr(3), &reason);
          if (!bundle) {
            b.supported = false;
            warnings.push_back(
                {id, WarningType::CannotCreateBehaviour, reason + " (timed, no effect)"});
          } else {
            const float amount = std::clamp(
                a.count("amount") ? std::strtof(attr("amount").c_str(), nullptr) : 0.5f, 0.0f, 1.0f);
            b.expression = evaluate_bundle(*bundle, amount, AnsMode::None);
          }
        } else if (!lex.empty() && lexeme_action_units(lex).empty()) {
          b.supported = false;
          warnings.push_back({id, WarningType::CannotCreateBehaviour,
                              "unknown lexeme '" + lex + "' (timed, no effect)"});
        } else if (lex.empty() && attr("au").empty()) {
          b.supported = false;
          warnings.push_back({id, WarningType::CannotCreateBehaviour,
                              std::string(name) + " without lexeme or au (timed, no effect)"});
        }
        break;
      }
      case BehaviourType::Emotion: {
        std::vector<Warning> found;
        std::optional<EmotionRequest> request = resolve_emotion(b.source, *res_.expressions, found);
        for (auto& w : found) {
          w.id = block_.id + ":" + w.id;
          if (!request) w.description += " (timed, no effect)";
          warnings.push_back(std::move(w));
        }
        if (request) b.expression = std::move(request->value);
        else b.supported = false;
        break;
      }
      case BehaviourType::Head: {
        const std::string lex = attr("lexeme");
        if (lex != "NOD" && lex != "SHAKE" && lex != "TILT") {
          b.supported = false;
          warnings.push_back({id, WarningType::CannotCreateBehaviour,
                              "unknown head lexeme '" + lex + "' (timed, no motion)"});
        }
        break;
      }
      case BehaviourType::Effector:
      case BehaviourType::EffectorShift: {
        const std::string n = attr("name");
        bool known = false;
        for (const char* e : kEffectorNames) known = known || n == e;
        if (!known) {
          b.supported = false;
          warnings.push_back({id, WarningType::CannotCreateBehaviour,
                              "unknown effector '" + n + "' (timed, no effect)"});
        }
        break;
      }
      default: break;
    }
  }

  const bml::Block& block_;
  const ScheduleContext& ctx_;
  const Resources& res_;
  Extras extras_;
  Vec3f gazeCursor_ = ctx_.gazeFrom;  // where the next gaze of the block starts from
  std::vector<Work> work_;
  std::vector<bool> forced_;
  std::unordered_map<std::string, int> index_;
  std::vector<Group> groups_;
  std::vector<Order> orders_;
  std::vector<std::vector<std::pair<int, int>>> memberships_;  // per behaviour: (group, member)
  std::vector<std::vector<int>> ordersOf_;                     // per behaviour: orders it is in
  std::vector<std::optional<double>> groupFixed_;  // per group: its first fixed member's time
  std::vector<std::size_t> firstPlaced_;  // per group: first member whose behaviour is placed
  std::vector<std::pair<std::string, Vec3f>> blockTargets_;
  std::vector<Warning> forcedWarnings_;
  std::vector<Warning> runWarnings_;
  std::vector<bool> constraintFailed_;
  std::vector<bool> runConstraintFailed_;
};

// The layout of a synthesised speech: start, each <sync> at its mark event, end at the end of
// the audio. `offsets` gets the exact seconds from start of each (proportions lose bits).
// Marks are never before an earlier one nor after the audio end; a mark named like start,
// end or an earlier mark is skipped, as in the estimate.
SyncLayout utterance_layout(const speech::SpeechUtterance& u, std::vector<double>& offsets) {
  const double d = std::max(0.0, u.duration);
  SyncLayout l{d, {{"start", 0.0}}};
  offsets.assign(1, 0.0);
  double last = 0.0;
  for (const auto& mark : u.marks) {
    bool clash = mark.id == "start" || mark.id == "end";
    for (const auto& s : l.syncs) clash = clash || s.first == mark.id;
    if (clash) continue;
    last = std::clamp(mark.time, last, d);
    l.syncs.emplace_back(mark.id, d > 0.0 ? last / d : 0.0);
    offsets.push_back(last);
  }
  l.syncs.emplace_back("end", 1.0);
  offsets.push_back(d);
  return l;
}

}  // namespace

speech::SpeechRequest speech_request(const bml::Behaviour& behaviour) {
  speech::SpeechRequest r;
  r.tokens = behaviour.speech;
  const auto& a = behaviour.attributes;
  if (auto it = a.find("vg:voice"); it != a.end() && !it->second.empty()) {
    r.voice = it->second;
  } else if (auto lang = a.find("xml:lang"); lang != a.end() && !lang->second.empty()) {
    r.voice = lang->second;
  }
  if (auto it = a.find("vg:rate"); it != a.end()) {
    // The parser has range-checked it; the synthesiser clamps again (with a warning).
    r.rateWpm = static_cast<int>(std::lround(std::strtod(it->second.c_str(), nullptr)));
  }
  return r;
}

SpeechUtterances synthesize_speech(const bml::Block& block,
                                   const speech::SpeechSynthesizer& synthesizer) {
  SpeechUtterances out;
  for (const auto& b : block.behaviours) {
    if (b.type != BehaviourType::Speech) continue;
    auto& slot = out.byId[b.id];
    if (synthesizer.available())
      slot = std::make_shared<const speech::SpeechUtterance>(
          synthesizer.synthesize(speech_request(b)));
  }
  return out;
}

ScheduleResult schedule_block(const bml::Block& block, const ScheduleContext& context) {
  const Resources res = resources_of(context);
  const bool needsExtras = std::any_of(block.behaviours.begin(), block.behaviours.end(),
                                       [&](const bml::Behaviour& b) {
                                         return b.type == BehaviourType::Appraisal ||
                                                b.type == BehaviourType::Animation ||
                                                (b.type == BehaviourType::Speech &&
                                                 context.speech != nullptr);
                                       });
  if (!needsExtras) return Scheduler(block, context, res, {}).run();

  // vg:appraisal expands into faceFacs and vg:ans behaviours placed right after it (so they
  // keep document order), timed from its sync points; vg:animation takes its clip's length.
  bml::Block expanded;
  expanded.id = block.id;
  expanded.characterId = block.characterId;
  expanded.composition = block.composition;
  expanded.constraints = block.constraints;
  expanded.behaviours.reserve(block.behaviours.size());
  Extras extras;
  std::set<std::string, std::less<>> ids;
  for (const auto& b : block.behaviours) ids.insert(b.id);
  auto push = [&](const bml::Behaviour& b, std::optional<SyncLayout> layout,
                  std::string from = {}) {
    expanded.behaviours.push_back(b);
    extras.layouts.push_back(std::move(layout));
    extras.animations.emplace_back();
    extras.repeats.push_back(1);
    extras.expandedFrom.push_back(std::move(from));
    extras.unsupported.push_back(false);
    extras.utterances.emplace_back();
    extras.offsets.emplace_back();
  };
  auto prefixed = [&](std::vector<Warning>& found) {
    for (auto& w : found) {
      w.id = block.id + ":" + w.id;
      extras.warnings.push_back(std::move(w));
    }
  };
  for (const auto& b : block.behaviours) {
    if (b.type == BehaviourType::Appraisal && res.appraisal) {
      AppraisalExpansion expansion = expand_appraisal(b, *res.appraisal);
      prefixed(expansion.warnings);
      push(b, appraisal_layout(expansion.minimumDuration));
      for (auto& e : expansion.behaviours) {
        if (!ids.insert(e.id).second) {
          extras.warnings.push_back({block.id + ":" + e.id, WarningType::CannotCreateBehaviour,
                                     "id of an expanded appraisal behaviour is already used in "
                                     "the block: that check's action dropped"});
          continue;
        }
        push(e, std::nullopt, b.id);
      }
    } else if (b.type == BehaviourType::Animation) {
      std::vector<Warning> found;
      std::optional<AnimationRequest> request = resolve_animation(b, *res.clips, found);
      if (!request)
        for (auto& w : found) w.description += " (timed, no effect)";
      prefixed(found);
      std::optional<SyncLayout> layout;
      int repeat = 1;
      if (auto it = b.attributes.find("repeat"); it != b.attributes.end())
        repeat = std::max(1, std::atoi(it->second.c_str()));
      if (request) {
        // The clip plays unenveloped from start to end (attackPeak and relax at the ends);
        // giving them fades it in and out.
        layout = SyncLayout{request->duration * repeat,
                            {{"start", 0.0}, {"attackPeak", 0.0}, {"relax", 1.0}, {"end", 1.0}}};
      }
      push(b, std::move(layout));
      extras.animations.back() = request;
      extras.repeats.back() = repeat;
      extras.unsupported.back() = !request;
    } else if (b.type == BehaviourType::Speech && context.speech) {
      const auto found = context.speech->byId.find(b.id);
      if (found == context.speech->byId.end() || !found->second) {
        extras.warnings.push_back({block.id + ":" + b.id, WarningType::CannotCreateBehaviour,
                                   "speech synthesis is unavailable: timed by the text "
                                   "estimate, no audio and no mouth movement"});
        push(b, std::nullopt);
        continue;
      }
      const std::shared_ptr<const speech::SpeechUtterance>& utterance = found->second;
      for (const auto& text : utterance->warnings)
        extras.warnings.push_back(
            {block.id + ":" + b.id, WarningType::CustomAttributeNotSupported, text});
      std::vector<double> offsets;
      SyncLayout layout = utterance_layout(*utterance, offsets);
      push(b, std::move(layout));
      extras.utterances.back() = utterance;
      extras.offsets.back() = std::move(offsets);
    } else {
      push(b, std::nullopt);
    }
  }
  return Scheduler(expanded, context, res, std::move(extras)).run();
}

}  // namespace vagus
