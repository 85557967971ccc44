// Appraisal after Scherer's component process model: a vg:appraisal behaviour becomes timed
// faceFacs and vg:ans behaviours, one group per stimulus evaluation check, in check order.
//
//   auto table = vagus::AppraisalTable::builtin();            // data/appraisal/scherer.json
//   auto expansion = vagus::expand_appraisal(behaviour, *table.table);
//   for (auto& w : expansion.warnings) queue(w);              // out-of-range values, ...
//   for (auto& b : expansion.behaviours) schedule(b);         // like any parsed behaviour
//
// <vg:appraisal id="a1" novelty="0.8" pleasantness="-0.6" goalConduciveness="-0.5"
//               copingPotential="-0.7" normCompatibility="0" amount="1" ans="consistent"/>
// expands into behaviours with ids "a1_novelty_au1", "a1_novelty_ans", ..., each timed from
// the appraisal's own sync points: start="a1:start+0.1", attackPeak="a1:start+0.3",
// relax="a1:relax", end="a1:end". The appraisal itself stays on the timeline as the anchor
// that gives those sync points (and its own feedback); the scheduler gives it at least
// `minimumDuration` when its timing leaves it open. Pure: no clock, no scheduler state.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/bml/ast.h"
#include "vagus/bml/warning.h"
#include "vagus/expressions.h"
#include "vagus/face_state.h"

namespace vagus {

// One predicted facial action of a check outcome.
struct AppraisalActionUnit {
  int au = 0;
  Side side = Side::Both;
  float weight = 0.0f;  // 0..100 at |dimension value| = 1 and amount = 1
};

// The prediction for one sign of one dimension ("novelty high", "pleasantness low").
struct AppraisalOutcome {
  std::string label;                       // "high", "unpleasant", "obstructive", ...
  std::vector<AppraisalActionUnit> actionUnits;
  float sympathetic = 0.0f;                // tones at |value| = 1, 0..100
  float parasympathetic = 0.0f;
  std::vector<std::string> sources;        // keys of AppraisalTable::references
};

// One appraisal dimension, a BML attribute of vg:appraisal.
struct AppraisalDimension {
  std::string attribute;                   // "novelty", "control", ...
  std::string fallback;                    // attribute used when this one is absent
                                           // ("copingPotential" for control and power)
  AppraisalOutcome positive, negative;     // value > 0, value < 0
};

// One stimulus evaluation check, in sequence order.
struct AppraisalCheck {
  std::string name;                        // "novelty", "copingPotential", ... (in ids)
  double onset = 0.0;                      // seconds after the appraisal's start
  std::vector<AppraisalDimension> dimensions;
  std::vector<std::string> sources;
};

struct AppraisalTable {
  std::string name;
  std::string description;
  std::map<std::string, std::string> references;  // citation key -> full citation
  std::vector<std::string> sources;                // keys, for the table as a whole
  std::vector<AppraisalCheck> checks;      // in check order, onsets non-decreasing
  double attack = 0.2;                     // onset -> attackPeak of every expanded behaviour
  float threshold = 0.05f;                 // |value| below this expresses nothing
  std::vector<std::string> attributes;     // every attribute the table reads (derived)
  std::string file;

  // data_directory()/appraisal/scherer.json, read once per call.
  struct Loaded;
  static Loaded builtin();
};

struct AppraisalTable::Loaded {
  std::optional<AppraisalTable> table;     // absent when the file cannot be used
  std::vector<DataIssue> issues;
};

std::optional<AppraisalTable> parse_appraisal_table(std::string_view text,
                                                    const std::string& file,
                                                    std::vector<DataIssue>& issues);
AppraisalTable::Loaded load_appraisal_table(const std::filesystem::path& file);

// Limits of a vg:appraisal behaviour.
inline constexpr double kAppraisalMinValue = -1.0;  // every dimension, clamped with a warning
inline constexpr double kAppraisalMaxValue = 1.0;

struct AppraisalExpansion {
  std::vector<bml::Behaviour> behaviours;  // in check order, AUs ascending inside a check
  std::vector<bml::Warning> warnings;      // id "<appraisalId>" (block id left to the caller)
  // Seconds after the appraisal's start at which the last expressed check reaches its attack
  // peak (last onset + attack; 0 when nothing is expressed). The expanded behaviours relax at
  // the appraisal's relax, so the scheduler must place that relax no earlier than this when
  // the BML leaves it open (sync points of a behaviour may not decrease).
  double minimumDuration = 0.0;
};

// Expands a vg:appraisal behaviour (its attributes, by local name). Attributes:
//  - every dimension attribute of the table, -1..1 (clamped, PARSING_FAILURE warning when
//    outside; ignored with PARSING_FAILURE when not a number);
//  - amount 0..1 (default 1): scales every AU and tone;
//  - ans = consistent | inconsistent | none (default consistent): tones per check, swapped,
//    or left out.
// Unknown attributes give CUSTOM_ATTRIBUTE_NOT_SUPPORTED. `required` is inherited.
AppraisalExpansion expand_appraisal(const bml::Behaviour& appraisal, const AppraisalTable& table);

}  // namespace vagus
