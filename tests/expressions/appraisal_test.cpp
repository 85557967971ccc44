// Appraisal: the shipped Scherer table, and expand_appraisal's AUs, tones, ids and timing.
#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>

#include "vagus/appraisal.h"

namespace vagus {
namespace {

const AppraisalTable& table() {
  static const AppraisalTable::Loaded loaded = AppraisalTable::builtin();
  return *loaded.table;
}

bml::Behaviour appraisal(std::map<std::string, std::string> attributes, std::string id = "a1") {
  bml::Behaviour b;
  b.id = std::move(id);
  b.type = bml::BehaviourType::Appraisal;
  b.attributes = std::move(attributes);
  return b;
}

double number(const std::string& text) {
  double v = 0.0;
  std::from_chars(text.data(), text.data() + text.size(), v);
  return v;
}

const bml::SyncSpec* timing(const bml::Behaviour& b, const std::string& sync) {
  for (const auto& s : b.timing) {
    if (s.sync == sync) return &s;
  }
  return nullptr;
}

const bml::Behaviour* by_id(const AppraisalExpansion& e, const std::string& id) {
  for (const auto& b : e.behaviours) {
    if (b.id == id) return &b;
  }
  return nullptr;
}

const AppraisalCheck& check(const std::string& name) {
  for (const auto& c : table().checks) {
    if (c.name == name) return c;
  }
  throw std::runtime_error("no check " + name);
}

TEST(AppraisalTable, ShippedTableLoadsInCheckOrder) {
  const AppraisalTable::Loaded loaded = AppraisalTable::builtin();
  for (const auto& issue : loaded.issues) ADD_FAILURE() << issue.to_string();
  ASSERT_TRUE(loaded.table.has_value());
  const auto& checks = loaded.table->checks;
  std::vector<std::string> names;
  std::vector<double> onsets;
  for (const auto& c : checks) {
    names.push_back(c.name);
    onsets.push_back(c.onset);
    EXPECT_FALSE(c.sources.empty()) << c.name;  // every check says where it comes from
  }
  EXPECT_EQ(names, (std::vector<std::string>{"novelty", "pleasantness", "goalConduciveness",
                                             "copingPotential", "normCompatibility"}));
  // Cumulative timing after Gentsch et al. 2015 (facts.md): about 0.1, 0.3, 0.6, 0.8 s.
  ASSERT_EQ(onsets.size(), 5u);
  EXPECT_DOUBLE_EQ(onsets[0], 0.1);
  EXPECT_DOUBLE_EQ(onsets[1], 0.3);
  EXPECT_DOUBLE_EQ(onsets[2], 0.6);
  EXPECT_DOUBLE_EQ(onsets[3], 0.8);
  EXPECT_GT(onsets[4], onsets[3]);
  EXPECT_EQ(loaded.table->attributes,
            (std::vector<std::string>{"control", "copingPotential", "goalConduciveness",
                                      "normCompatibility", "novelty", "pleasantness", "power"}));
  // Every outcome cites sources that the table defines.
  for (const auto& c : checks) {
    for (const auto& d : c.dimensions) {
      for (const auto* o : {&d.positive, &d.negative}) {
        EXPECT_FALSE(o->sources.empty()) << c.name << " " << o->label;
        for (const auto& s : o->sources) EXPECT_TRUE(loaded.table->references.count(s)) << s;
      }
    }
  }
  // The predictions of facts.md: novelty high 1+2+5, norm violation unilateral.
  const auto& novelty = check("novelty").dimensions.at(0).positive;
  std::vector<int> aus;
  for (const auto& u : novelty.actionUnits) aus.push_back(u.au);
  for (int au : {1, 2, 5}) EXPECT_NE(std::find(aus.begin(), aus.end(), au), aus.end()) << au;
  for (const auto& u : check("normCompatibility").dimensions.at(0).negative.actionUnits) {
    EXPECT_NE(u.side, Side::Both) << "AU" << u.au;
  }
}

// One check: exactly the table's AUs with weight x value, the table's tones, timed from the
// appraisal's own sync points at the check's onset.
TEST(ExpandAppraisal, NoveltyGivesTheTablesAusAndTiming) {
  const auto e = expand_appraisal(appraisal({{"novelty", "0.8"}}), table());
  EXPECT_TRUE(e.warnings.empty());
  const AppraisalOutcome& high = check("novelty").dimensions.at(0).positive;
  ASSERT_EQ(e.behaviours.size(), high.actionUnits.size() + 1);  // + the vg:ans
  for (const auto& unit : high.actionUnits) {
    const auto* b = by_id(e, "a1_novelty_au" + std::to_string(unit.au));
    ASSERT_NE(b, nullptr) << unit.au;
    EXPECT_EQ(b->type, bml::BehaviourType::FaceFacs);
    EXPECT_EQ(b->attributes.at("au"), std::to_string(unit.au));
    EXPECT_EQ(b->attributes.at("side"), "BOTH");
    EXPECT_NEAR(number(b->attributes.at("amount")), unit.weight / 100.0 * 0.8, 1e-6);
    const auto* start = timing(*b, "start");
    ASSERT_NE(start, nullptr);
    ASSERT_TRUE(start->value.ref.has_value());
    EXPECT_EQ(start->value.ref->behaviour, "a1");
    EXPECT_EQ(start->value.ref->sync, "start");
    EXPECT_TRUE(start->value.ref->block.empty());
    EXPECT_DOUBLE_EQ(start->value.ref->offset, 0.1);
    const auto* peak = timing(*b, "attackPeak");
    ASSERT_NE(peak, nullptr);
    EXPECT_DOUBLE_EQ(peak->value.ref->offset, 0.1 + table().attack);
    EXPECT_EQ(timing(*b, "relax")->value.ref->sync, "relax");
    EXPECT_EQ(timing(*b, "end")->value.ref->sync, "end");
    EXPECT_EQ(timing(*b, "end")->value.ref->behaviour, "a1");
  }
  const auto* ans = by_id(e, "a1_novelty_ans");
  ASSERT_NE(ans, nullptr);
  EXPECT_EQ(ans->type, bml::BehaviourType::Ans);
  EXPECT_NEAR(number(ans->attributes.at("sympathetic")), high.sympathetic * 0.8, 1e-4);
  EXPECT_NEAR(number(ans->attributes.at("parasympathetic")), high.parasympathetic * 0.8, 1e-4);
  EXPECT_DOUBLE_EQ(e.minimumDuration, 0.1 + table().attack);
}

TEST(ExpandAppraisal, AllChecksComeInCheckOrderWithCumulativeOnsets) {
  const auto e = expand_appraisal(appraisal({{"novelty", "1"},
                                             {"pleasantness", "-0.6"},
                                             {"goalConduciveness", "-0.5"},
                                             {"copingPotential", "-0.7"},
                                             {"normCompatibility", "-1"}}),
                                  table());
  EXPECT_TRUE(e.warnings.empty());
  std::vector<std::string> order;
  double lastOnset = -1.0;
  for (const auto& b : e.behaviours) {
    const double onset = timing(b, "start")->value.ref->offset;
    EXPECT_GE(onset, lastOnset) << b.id;  // never earlier than the behaviour before it
    lastOnset = onset;
    const std::string name = b.id.substr(3, b.id.find('_', 3) - 3);
    if (order.empty() || order.back() != name) order.push_back(name);
    EXPECT_DOUBLE_EQ(onset, check(name).onset) << b.id;
  }
  EXPECT_EQ(order, (std::vector<std::string>{"novelty", "pleasantness", "goalConduciveness",
                                             "copingPotential", "normCompatibility"}));
  // Negative values take the negative outcomes: unpleasant brings AU9, obstruction AU23,
  // low coping (control and power through copingPotential) AU20 and AU41, norm violation a
  // unilateral AU14.
  EXPECT_NE(by_id(e, "a1_pleasantness_au9"), nullptr);
  EXPECT_EQ(by_id(e, "a1_pleasantness_au12"), nullptr);
  EXPECT_NE(by_id(e, "a1_goalConduciveness_au23"), nullptr);
  EXPECT_NE(by_id(e, "a1_copingPotential_au20"), nullptr);
  EXPECT_NE(by_id(e, "a1_copingPotential_au41"), nullptr);
  const auto* au14 = by_id(e, "a1_normCompatibility_au14_left");
  ASSERT_NE(au14, nullptr);
  EXPECT_EQ(au14->attributes.at("side"), "LEFT");
  EXPECT_DOUBLE_EQ(e.minimumDuration, check("normCompatibility").onset + table().attack);
}

TEST(ExpandAppraisal, CopingPotentialFeedsControlAndPowerUnlessGiven) {
  // Low power alone: the power outcome, not the control one.
  const auto power = expand_appraisal(appraisal({{"power", "-1"}}), table());
  EXPECT_NE(by_id(power, "a1_copingPotential_au20"), nullptr);
  EXPECT_EQ(by_id(power, "a1_copingPotential_au41"), nullptr);
  // copingPotential high, control explicitly low: control's low outcome plus power's high one.
  const auto mixed =
      expand_appraisal(appraisal({{"copingPotential", "0.9"}, {"control", "-0.9"}}), table());
  EXPECT_NE(by_id(mixed, "a1_copingPotential_au41"), nullptr);  // no control
  EXPECT_NE(by_id(mixed, "a1_copingPotential_au10"), nullptr);  // high power
  EXPECT_EQ(by_id(mixed, "a1_copingPotential_au23"), nullptr);  // not high control
}

TEST(ExpandAppraisal, SharedActionUnitInOneCheckIsExpressedOnceAtTheStrongerValue) {
  // High control and high power both predict AU4.
  const auto e = expand_appraisal(appraisal({{"control", "0.5"}, {"power", "1"}}), table());
  int au4 = 0;
  for (const auto& b : e.behaviours) au4 += b.id == "a1_copingPotential_au4";
  EXPECT_EQ(au4, 1);
  float strongest = 0.0f;
  for (const auto& d : check("copingPotential").dimensions) {
    const float v = d.attribute == "power" ? 1.0f : 0.5f;
    for (const auto& u : d.positive.actionUnits) {
      if (u.au == 4) strongest = std::max(strongest, u.weight / 100.0f * v);
    }
  }
  EXPECT_NEAR(number(by_id(e, "a1_copingPotential_au4")->attributes.at("amount")), strongest, 1e-6);
}

TEST(ExpandAppraisal, AmountAnsModeAndThreshold) {
  const auto half = expand_appraisal(appraisal({{"pleasantness", "1"}, {"amount", "0.5"}}), table());
  const auto full = expand_appraisal(appraisal({{"pleasantness", "1"}}), table());
  ASSERT_EQ(half.behaviours.size(), full.behaviours.size());
  for (std::size_t i = 0; i < half.behaviours.size(); ++i) {
    for (const char* attr : {"amount", "sympathetic", "parasympathetic"}) {
      if (!full.behaviours[i].attributes.count(attr)) continue;
      EXPECT_NEAR(number(half.behaviours[i].attributes.at(attr)),
                  0.5 * number(full.behaviours[i].attributes.at(attr)), 1e-5);
    }
  }
  const auto none = expand_appraisal(appraisal({{"pleasantness", "1"}, {"ans", "none"}}), table());
  EXPECT_EQ(by_id(none, "a1_pleasantness_ans"), nullptr);
  EXPECT_EQ(none.behaviours.size() + 1, full.behaviours.size());
  const auto swapped =
      expand_appraisal(appraisal({{"pleasantness", "1"}, {"ans", "inconsistent"}}), table());
  const auto* a = by_id(full, "a1_pleasantness_ans");
  const auto* s = by_id(swapped, "a1_pleasantness_ans");
  ASSERT_TRUE(a && s);
  EXPECT_EQ(a->attributes.at("sympathetic"), s->attributes.at("parasympathetic"));
  EXPECT_EQ(a->attributes.at("parasympathetic"), s->attributes.at("sympathetic"));
  // Below the threshold nothing is expressed; zero everywhere is a neutral appraisal.
  const auto faint = expand_appraisal(
      appraisal({{"novelty", std::to_string(table().threshold * 0.5)}}), table());
  EXPECT_TRUE(faint.behaviours.empty());
  EXPECT_DOUBLE_EQ(faint.minimumDuration, 0.0);
  EXPECT_TRUE(expand_appraisal(appraisal({}), table()).behaviours.empty());
}

TEST(ExpandAppraisal, OutOfRangeAndMalformedValuesWarn) {
  auto b = appraisal({{"novelty", "1.7"}, {"pleasantness", "lovely"}, {"novelity", "1"}});
  b.required = true;
  const auto e = expand_appraisal(b, table());
  ASSERT_EQ(e.warnings.size(), 3u);
  std::map<std::string, bml::WarningType> byText;
  for (const auto& w : e.warnings) {
    EXPECT_EQ(w.id, "a1");
    byText[w.description] = w.type;
  }
  bool clamped = false, malformed = false, unknown = false;
  for (const auto& [text, type] : byText) {
    if (text.find("clamped to 1") != std::string::npos) clamped = type == bml::WarningType::ParsingFailure;
    if (text.find("\"lovely\" is not a number") != std::string::npos) malformed = type == bml::WarningType::ParsingFailure;
    if (text.find("\"novelity\"") != std::string::npos) unknown = type == bml::WarningType::CustomAttributeNotSupported;
  }
  EXPECT_TRUE(clamped);
  EXPECT_TRUE(malformed);
  EXPECT_TRUE(unknown);
  // novelty was clamped to 1 and still expressed at full strength; required is inherited.
  const auto* au1 = by_id(e, "a1_novelty_au1");
  ASSERT_NE(au1, nullptr);
  EXPECT_TRUE(au1->required);
  const auto full = expand_appraisal(appraisal({{"novelty", "1"}}), table());
  EXPECT_EQ(au1->attributes.at("amount"), by_id(full, "a1_novelty_au1")->attributes.at("amount"));
  EXPECT_EQ(by_id(e, "a1_pleasantness_au12"), nullptr);
}

TEST(ExpandAppraisal, WithoutAnIdNothingCanBeTimed) {
  const auto e = expand_appraisal(appraisal({{"novelty", "1"}}, ""), table());
  EXPECT_TRUE(e.behaviours.empty());
  ASSERT_EQ(e.warnings.size(), 1u);
  EXPECT_EQ(e.warnings[0].type, bml::WarningType::CannotCreateBehaviour);
}

TEST(AppraisalTableFile, ErrorsNameTheField) {
  std::vector<DataIssue> issues;
  const char* text =
      "{\"format\": \"vagus-appraisal\", \"version\": 1, \"name\": \"t\",\n"
      "\"references\": {\"a\": \"A 2000\"},\n"
      "\"checks\": [\n"
      " {\"name\": \"first\", \"onset\": 0.5, \"sources\": [\"a\"], \"dimensions\": []},\n"
      " {\"name\": \"second\", \"onset\": 0.2, \"sources\": [\"b\"], \"dimensions\": []}\n"
      "]}";
  EXPECT_FALSE(parse_appraisal_table(text, "t.json", issues).has_value());
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[0].field, "/checks/1/onset");
  EXPECT_EQ(issues[0].line, 5);
  EXPECT_NE(issues[0].message.find("in sequence"), std::string::npos);
  EXPECT_EQ(issues[1].field, "/checks/1/sources/0");
  EXPECT_NE(issues[1].message.find("not a key of /references"), std::string::npos);
}

}  // namespace
}  // namespace vagus
