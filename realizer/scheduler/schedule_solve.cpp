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
//
// The expanded block comes from schedule_expand.cpp; each behaviour that survives is checked
// against the character (schedule_support.cpp) as it is added to the result.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "schedule_detail.h"
#include "vagus/bml/ast.h"
#include "vagus/bml/warning.h"
#include "vagus/oculomotor.h"
#include "vagus/scheduler.h"

namespace vagus::schedule_detail {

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

  // Null when the block was taken as it is (nothing in it needed expanding).
  const BehaviourExtras* extras_of(std::size_t i) const {
    return i < extras_.behaviours.size() ? &extras_.behaviours[i] : nullptr;
  }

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
      const BehaviourExtras* extra = extras_of(i);
      if (extra && extra->layout) {
        work_[i].layout = *extra->layout;
      } else {
        work_[i].layout = default_layout(bs[i]);
      }
      if (extra) work_[i].rigid = extra->offsets;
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
      if (const BehaviourExtras* extra = extras_of(i)) {
        out.animation = extra->animation;
        out.repeat = extra->repeat;
        out.expandedFrom = extra->expandedFrom;
        if (extra->unsupported) out.supported = false;
        out.utterance = extra->utterance;
      }
      for (std::size_t s = 0; s < w.layout.syncs.size(); ++s)
        out.syncs.push_back({w.layout.syncs[s].first, *w.t[s]});
      check_support(out, block_.id, ctx_, res_, result.warnings);
      tb.end = std::max(tb.end, out.end());
      tb.behaviours.push_back(std::move(out));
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

}  // namespace

ScheduleResult solve_block(const bml::Block& block, const ScheduleContext& context,
                           const Resources& resources, Extras extras) {
  return Scheduler(block, context, resources, std::move(extras)).run();
}

}  // namespace vagus::schedule_detail
