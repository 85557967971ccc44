// Scherer's component process model as data: reading the mapping table and expanding a
// vg:appraisal behaviour into timed faceFacs and vg:ans behaviours.
#include "vagus/appraisal.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <sstream>

#include "json_support.h"

namespace vagus {

using detail::json;
using detail::pointer_append;

namespace {

// Shortest text that reads back to the same value.
std::string format_number(double v) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}
std::string format_number(float v) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}

void parse_sources(detail::JsonContext& ctx, const json& object, const std::string& pointer,
                   const std::map<std::string, std::string>& references,
                   std::vector<std::string>& out) {
  out = ctx.string_list(object, pointer, "sources");
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!references.count(out[i])) {
      ctx.error(pointer_append(pointer_append(pointer, "sources"), i),
                "source \"" + out[i] + "\" is not a key of /references");
    }
  }
}

void parse_outcome(detail::JsonContext& ctx, const json& parent, const std::string& pointer,
                   std::string_view key, const std::map<std::string, std::string>& references,
                   AppraisalOutcome& outcome) {
  const json* object = ctx.member(parent, pointer, key, true);
  const std::string where = pointer_append(pointer, key);
  if (object == nullptr || !ctx.is_object(*object, where)) return;
  ctx.unknown_fields(*object, where, {"label", "actionUnits", "ans", "sources", "note"});
  outcome.label = ctx.string(*object, where, "label", false).value_or(std::string(key));
  if (const json* units = ctx.member(*object, where, "actionUnits", true)) {
    const std::string uwhere = pointer_append(where, "actionUnits");
    if (!units->is_array()) {
      ctx.error(uwhere, "expected an array of {au, weight, side}");
    } else {
      for (std::size_t i = 0; i < units->size(); ++i) {
        const std::string e = pointer_append(uwhere, i);
        const json& entry = (*units)[i];
        if (!ctx.is_object(entry, e)) continue;
        ctx.unknown_fields(entry, e, {"au", "weight", "side", "note"});
        const auto au = ctx.number(entry, e, "au", true, 1, kMaxActionUnit);
        const auto weight = ctx.number(entry, e, "weight", true, 0, 100);
        const auto side = ctx.side(entry, e, "side");
        if (au && std::floor(*au) != *au) {
          ctx.error(pointer_append(e, "au"), "AU number must be an integer");
          continue;
        }
        if (au && weight && side) {
          outcome.actionUnits.push_back(
              {static_cast<int>(*au), *side, static_cast<float>(*weight)});
        }
      }
    }
  }
  if (const json* ans = ctx.member(*object, where, "ans", false)) {
    const std::string awhere = pointer_append(where, "ans");
    if (ctx.is_object(*ans, awhere)) {
      ctx.unknown_fields(*ans, awhere, {"sympathetic", "parasympathetic", "note"});
      outcome.sympathetic =
          static_cast<float>(ctx.number(*ans, awhere, "sympathetic", true, 0, 100).value_or(0));
      outcome.parasympathetic = static_cast<float>(
          ctx.number(*ans, awhere, "parasympathetic", true, 0, 100).value_or(0));
    }
  }
  parse_sources(ctx, *object, where, references, outcome.sources);
}

// Attributes of vg:appraisal besides the table's dimensions, and the sync point names that a
// parser might leave among the attributes.
constexpr std::string_view kOwnAttributes[] = {"id", "amount", "ans", "start", "attackPeak",
                                               "relax", "end"};

bml::SyncSpec sync_at(const std::string& id, const char* name, const char* anchor, double offset) {
  bml::SyncRef ref;
  ref.behaviour = id;
  ref.sync = anchor;
  ref.offset = offset;
  bml::SyncSpec spec;
  spec.sync = name;
  spec.value.ref = ref;
  return spec;
}

}  // namespace

std::optional<AppraisalTable> parse_appraisal_table(std::string_view text,
                                                    const std::string& file,
                                                    std::vector<DataIssue>& issues) {
  detail::JsonContext ctx(text, file, issues);
  const auto root = ctx.parse();
  if (!root || !ctx.is_object(*root, "")) return std::nullopt;
  ctx.header(*root, "vagus-appraisal", 1);
  ctx.unknown_fields(*root, "", {"format", "version", "name", "description", "references",
                                 "sources", "attack", "threshold", "checks", "note"});
  AppraisalTable table;
  table.file = file;
  table.name = ctx.string(*root, "", "name", true).value_or("");
  table.description = ctx.string(*root, "", "description", false).value_or("");
  if (const json* refs = ctx.member(*root, "", "references", true)) {
    if (ctx.is_object(*refs, "/references")) {
      for (auto it = refs->begin(); it != refs->end(); ++it) {
        if (!it.value().is_string()) {
          ctx.error(pointer_append("/references", it.key()), "expected a citation string");
          continue;
        }
        table.references[it.key()] = it.value().get<std::string>();
      }
    }
  }
  parse_sources(ctx, *root, "", table.references, table.sources);
  table.attack = ctx.number(*root, "", "attack", false, 0.0, 10.0).value_or(table.attack);
  table.threshold = static_cast<float>(
      ctx.number(*root, "", "threshold", false, 0.0, 1.0).value_or(table.threshold));

  const json* checks = ctx.member(*root, "", "checks", true);
  if (checks != nullptr && !checks->is_array()) ctx.error("/checks", "expected an array of checks");
  std::set<std::string> checkNames, attributes;
  if (checks != nullptr && checks->is_array()) {
    double previousOnset = 0.0;
    for (std::size_t c = 0; c < checks->size(); ++c) {
      const std::string where = pointer_append("/checks", c);
      const json& object = (*checks)[c];
      if (!ctx.is_object(object, where)) continue;
      ctx.unknown_fields(object, where, {"name", "onset", "dimensions", "sources", "note"});
      AppraisalCheck check;
      check.name = ctx.string(object, where, "name", true).value_or("");
      if (!check.name.empty() && !checkNames.insert(check.name).second) {
        ctx.error(pointer_append(where, "name"), "check \"" + check.name + "\" appears twice");
      }
      if (const auto onset = ctx.number(object, where, "onset", true, 0.0, 60.0)) {
        check.onset = *onset;
        // The sequence is the model: a check may not precede the one before it.
        if (check.onset < previousOnset) {
          ctx.error(pointer_append(where, "onset"),
                    "onset " + format_number(check.onset) + " s is earlier than the previous check's " +
                        format_number(previousOnset) + " s; checks run in sequence");
        }
        previousOnset = std::max(previousOnset, check.onset);
      }
      parse_sources(ctx, object, where, table.references, check.sources);
      const json* dims = ctx.member(object, where, "dimensions", true);
      const std::string dwhere = pointer_append(where, "dimensions");
      if (dims != nullptr && !dims->is_array()) ctx.error(dwhere, "expected an array of dimensions");
      if (dims != nullptr && dims->is_array()) {
        for (std::size_t d = 0; d < dims->size(); ++d) {
          const std::string e = pointer_append(dwhere, d);
          const json& dim = (*dims)[d];
          if (!ctx.is_object(dim, e)) continue;
          ctx.unknown_fields(dim, e, {"attribute", "fallback", "positive", "negative", "note"});
          AppraisalDimension dimension;
          dimension.attribute = ctx.string(dim, e, "attribute", true).value_or("");
          dimension.fallback = ctx.string(dim, e, "fallback", false).value_or("");
          if (!dimension.attribute.empty() && !attributes.insert(dimension.attribute).second) {
            ctx.error(pointer_append(e, "attribute"),
                      "attribute \"" + dimension.attribute + "\" is mapped twice");
          }
          parse_outcome(ctx, dim, e, "positive", table.references, dimension.positive);
          parse_outcome(ctx, dim, e, "negative", table.references, dimension.negative);
          check.dimensions.push_back(std::move(dimension));
        }
      }
      table.checks.push_back(std::move(check));
    }
  }
  if (ctx.failed()) return std::nullopt;
  std::set<std::string> all = attributes;
  for (const auto& check : table.checks) {
    for (const auto& dim : check.dimensions) {
      if (!dim.fallback.empty()) all.insert(dim.fallback);
    }
  }
  table.attributes.assign(all.begin(), all.end());
  return table;
}

AppraisalTable::Loaded load_appraisal_table(const std::filesystem::path& file) {
  AppraisalTable::Loaded loaded;
  const auto text = detail::read_text_file(file, loaded.issues);
  if (text) loaded.table = parse_appraisal_table(*text, file.string(), loaded.issues);
  return loaded;
}

AppraisalTable::Loaded AppraisalTable::builtin() {
  return load_appraisal_table(data_directory() / "appraisal" / "scherer.json");
}

AppraisalExpansion expand_appraisal(const bml::Behaviour& appraisal, const AppraisalTable& table) {
  AppraisalExpansion out;
  auto warn = [&](bml::WarningType type, std::string text) {
    out.warnings.push_back({appraisal.id, type, std::move(text)});
  };
  if (appraisal.id.empty()) {
    warn(bml::WarningType::CannotCreateBehaviour,
         "vg:appraisal needs an id: its checks are timed from its sync points");
    return out;
  }

  // A number in lo..hi, clamped with a warning; nullopt (with a warning) when not a number.
  auto read = [&](const std::string& name, double lo, double hi) -> std::optional<double> {
    const auto it = appraisal.attributes.find(name);
    if (it == appraisal.attributes.end()) return std::nullopt;
    double v = 0.0;
    const std::string& text = it->second;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
    if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v)) {
      warn(bml::WarningType::ParsingFailure,
           name + "=\"" + text + "\" is not a number; attribute ignored");
      return std::nullopt;
    }
    if (v < lo || v > hi) {
      const double c = std::clamp(v, lo, hi);
      warn(bml::WarningType::ParsingFailure, name + "=" + text + " outside " +
                                                 format_number(lo) + " .. " + format_number(hi) +
                                                 ", clamped to " + format_number(c));
      v = c;
    }
    return v;
  };

  for (const auto& [name, value] : appraisal.attributes) {
    const bool own = std::find(std::begin(kOwnAttributes), std::end(kOwnAttributes), name) !=
                     std::end(kOwnAttributes);
    const bool mapped =
        std::find(table.attributes.begin(), table.attributes.end(), name) != table.attributes.end();
    if (!own && !mapped) {
      warn(bml::WarningType::CustomAttributeNotSupported,
           "vg:appraisal has no attribute \"" + name + "\" (table \"" + table.name + "\"); ignored");
    }
  }

  const double amount = read("amount", 0.0, 1.0).value_or(1.0);
  AnsMode mode = AnsMode::Consistent;
  if (const auto it = appraisal.attributes.find("ans"); it != appraisal.attributes.end()) {
    if (const auto m = parse_ans_mode(it->second)) {
      mode = *m;
    } else {
      warn(bml::WarningType::ParsingFailure,
           "ans=\"" + it->second + "\" is not consistent, inconsistent or none; using consistent");
    }
  }
  // Values by attribute, read once each (so each bad value warns once).
  std::map<std::string, std::optional<double>> values;
  for (const auto& name : table.attributes) {
    values[name] = read(name, kAppraisalMinValue, kAppraisalMaxValue);
  }

  const std::string& id = appraisal.id;
  for (const auto& check : table.checks) {
    // (au, side) -> intensity 0..1. Two dimensions of one check predicting the same action
    // (control and power both lower the brows) express it once, at the stronger of the two.
    std::map<std::pair<int, Side>, float> units;
    float sympathetic = 0.0f, parasympathetic = 0.0f;
    bool expressed = false;
    for (const auto& dim : check.dimensions) {
      std::optional<double> v = values[dim.attribute];
      if (!v && !dim.fallback.empty()) v = values[dim.fallback];
      if (!v || std::abs(*v) < table.threshold) continue;
      const AppraisalOutcome& outcome = *v > 0 ? dim.positive : dim.negative;
      const float intensity = static_cast<float>(std::abs(*v) * amount);
      for (const auto& unit : outcome.actionUnits) {
        float& slot = units[{unit.au, unit.side}];
        slot = std::min(1.0f, std::max(slot, unit.weight / 100.0f * intensity));
      }
      sympathetic += outcome.sympathetic * intensity;
      parasympathetic += outcome.parasympathetic * intensity;
      expressed = expressed || intensity > 0.0f;
    }
    if (!expressed) continue;

    auto timed = [&](bml::Behaviour b) {
      b.timing.push_back(sync_at(id, "start", "start", check.onset));
      b.timing.push_back(sync_at(id, "attackPeak", "start", check.onset + table.attack));
      b.timing.push_back(sync_at(id, "relax", "relax", 0.0));
      b.timing.push_back(sync_at(id, "end", "end", 0.0));
      b.required = appraisal.required;
      b.line = appraisal.line;
      return b;
    };
    bool any = false;
    for (const auto& [key, intensity] : units) {
      if (intensity <= 0.0f) continue;
      bml::Behaviour b;
      b.type = bml::BehaviourType::FaceFacs;
      b.id = id + "_" + check.name + "_au" + std::to_string(key.first);
      if (key.second == Side::Left) b.id += "_left";
      if (key.second == Side::Right) b.id += "_right";
      b.attributes["au"] = std::to_string(key.first);
      b.attributes["side"] = detail::side_name(key.second);
      b.attributes["amount"] = format_number(intensity);
      out.behaviours.push_back(timed(std::move(b)));
      any = true;
    }
    if (mode != AnsMode::None && (sympathetic > 0.0f || parasympathetic > 0.0f)) {
      if (mode == AnsMode::Inconsistent) std::swap(sympathetic, parasympathetic);
      bml::Behaviour b;
      b.type = bml::BehaviourType::Ans;
      b.id = id + "_" + check.name + "_ans";
      b.attributes["sympathetic"] = format_number(std::min(100.0f, sympathetic));
      b.attributes["parasympathetic"] = format_number(std::min(100.0f, parasympathetic));
      out.behaviours.push_back(timed(std::move(b)));
      any = true;
    }
    if (any) out.minimumDuration = std::max(out.minimumDuration, check.onset + table.attack);
  }
  return out;
}

}  // namespace vagus
