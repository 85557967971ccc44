// Expression bundles: reading "vagus-expression" files and evaluating them.
#include <algorithm>
#include <set>

#include "json_support.h"
#include "vagus/expressions.h"

namespace vagus {

using detail::json;
using detail::pointer_append;

std::optional<AnsMode> parse_ans_mode(std::string_view text) {
  const std::string s = detail::lower(text);
  if (s == "consistent") return AnsMode::Consistent;
  if (s == "inconsistent") return AnsMode::Inconsistent;
  if (s == "none") return AnsMode::None;
  return std::nullopt;
}

const char* ans_mode_name(AnsMode mode) {
  switch (mode) {
    case AnsMode::Consistent: return "consistent";
    case AnsMode::Inconsistent: return "inconsistent";
    case AnsMode::None: break;
  }
  return "none";
}

ExpressionValue evaluate_bundle(const ExpressionBundle& bundle, float amount, AnsMode mode) {
  amount = std::clamp(amount, 0.0f, 1.0f);
  ExpressionValue out;
  std::set<int> units;
  for (const auto& unit : bundle.actionUnits) {
    if (unit.au <= 0 || unit.au > kMaxActionUnit) continue;
    const float add = unit.weight / 100.0f * amount;
    if (unit.side != Side::Right) {
      out.actionUnits.left[unit.au] = std::min(1.0f, out.actionUnits.left[unit.au] + add);
    }
    if (unit.side != Side::Left) {
      out.actionUnits.right[unit.au] = std::min(1.0f, out.actionUnits.right[unit.au] + add);
    }
    units.insert(unit.au);
  }
  out.units.assign(units.begin(), units.end());
  switch (mode) {
    case AnsMode::Consistent:
      out.hasTones = true;
      out.sympathetic = bundle.sympathetic * amount;
      out.parasympathetic = bundle.parasympathetic * amount;
      break;
    case AnsMode::Inconsistent:
      out.hasTones = true;
      out.sympathetic = bundle.parasympathetic * amount;
      out.parasympathetic = bundle.sympathetic * amount;
      break;
    case AnsMode::None: break;
  }
  return out;
}

std::optional<ExpressionBundle> parse_bundle(std::string_view text, const std::string& file,
                                             std::vector<DataIssue>& issues) {
  detail::JsonContext ctx(text, file, issues);
  const auto root = ctx.parse();
  if (!root) return std::nullopt;
  if (!ctx.is_object(*root, "")) return std::nullopt;
  ctx.header(*root, "vagus-expression", 1);
  ctx.unknown_fields(*root, "",
                     {"format", "version", "name", "aliases", "description", "sources",
                      "actionUnits", "ans"});

  ExpressionBundle bundle;
  bundle.file = file;
  if (const auto name = ctx.string(*root, "", "name", true)) {
    bundle.name = detail::lower(*name);
    if (bundle.name.empty()) ctx.error("/name", "name is empty");
  }
  for (const auto& alias : ctx.string_list(*root, "", "aliases")) {
    bundle.aliases.push_back(detail::lower(alias));
  }
  bundle.description = ctx.string(*root, "", "description", false).value_or("");
  bundle.sources = ctx.string_list(*root, "", "sources");

  if (const json* units = ctx.member(*root, "", "actionUnits", true)) {
    if (!units->is_array()) {
      ctx.error("/actionUnits", "expected an array of {au, weight, side}");
    } else {
      for (std::size_t i = 0; i < units->size(); ++i) {
        const std::string where = pointer_append("/actionUnits", i);
        const json& entry = (*units)[i];
        if (!ctx.is_object(entry, where)) continue;
        ctx.unknown_fields(entry, where, {"au", "weight", "side", "note"});
        const auto au = ctx.number(entry, where, "au", true, 1, kMaxActionUnit);
        const auto weight = ctx.number(entry, where, "weight", true, 0, 100);
        const auto side = ctx.side(entry, where, "side");
        if (au && static_cast<double>(static_cast<int>(*au)) != *au) {
          ctx.error(pointer_append(where, "au"), "AU number must be an integer");
          continue;
        }
        if (au && weight && side) {
          bundle.actionUnits.push_back({static_cast<int>(*au), *side, static_cast<float>(*weight)});
        }
      }
    }
  }
  if (const json* ans = ctx.member(*root, "", "ans", false)) {
    if (ctx.is_object(*ans, "/ans")) {
      ctx.unknown_fields(*ans, "/ans", {"sympathetic", "parasympathetic", "note"});
      bundle.sympathetic =
          static_cast<float>(ctx.number(*ans, "/ans", "sympathetic", true, 0, 100).value_or(0));
      bundle.parasympathetic = static_cast<float>(
          ctx.number(*ans, "/ans", "parasympathetic", true, 0, 100).value_or(0));
    }
  }
  if (ctx.failed()) return std::nullopt;
  return bundle;
}

ExpressionLibrary ExpressionLibrary::with_builtin() {
  ExpressionLibrary library;
  library.add_directory(data_directory() / "expressions");
  return library;
}

void ExpressionLibrary::add(ExpressionBundle bundle) {
  for (auto& alias : bundle.aliases) alias = detail::lower(alias);
  bundle.name = detail::lower(bundle.name);
  std::vector<std::string> keys{bundle.name};
  keys.insert(keys.end(), bundle.aliases.begin(), bundle.aliases.end());
  const std::size_t index = bundles_.size();
  // A bundle that takes over a name takes over every name of the bundle it replaces, so a
  // user's "happiness" also answers to the built-in alias "joy".
  std::set<std::size_t> replaced;
  for (const auto& key : keys) {
    if (const auto it = index_.find(key); it != index_.end()) replaced.insert(it->second);
  }
  for (auto& [key, target] : index_) {
    if (replaced.count(target)) target = index;
  }
  for (std::size_t old : replaced) {
    issues_.push_back({bundle.file, 0, "",
                       "bundle \"" + bundle.name + "\" replaces \"" + bundles_[old].name +
                           "\" from " + (bundles_[old].file.empty() ? std::string("code") : bundles_[old].file),
                       true});
  }
  for (const auto& key : keys) index_[key] = index;
  bundles_.push_back(std::move(bundle));
}

std::size_t ExpressionLibrary::add_directory(const std::filesystem::path& dir) {
  std::size_t taken = 0;
  std::set<std::string> seen;  // names defined in this directory: the first file keeps them
  for (const auto& file : detail::json_files(dir, issues_)) {
    const auto text = detail::read_text_file(file, issues_);
    if (!text) continue;
    const std::size_t before = issues_.size();
    auto bundle = parse_bundle(*text, file.string(), issues_);
    if (!bundle) {
      // Remember why, so that a lookup of "<stem>" can say what went wrong.
      for (std::size_t i = before; i < issues_.size(); ++i) {
        if (!issues_[i].warning) {
          failed_.emplace(detail::lower(file.stem().string()), issues_[i].to_string());
          break;
        }
      }
      continue;
    }
    bool clash = false;
    for (const auto& key : [&] {
           std::vector<std::string> k{bundle->name};
           k.insert(k.end(), bundle->aliases.begin(), bundle->aliases.end());
           return k;
         }()) {
      if (seen.count(key)) {
        issues_.push_back({file.string(), detail::locate_line(*text, "/name"), "/name",
                           "\"" + key + "\" is already defined in this directory; file skipped"});
        clash = true;
      }
    }
    if (clash) continue;
    seen.insert(bundle->name);
    seen.insert(bundle->aliases.begin(), bundle->aliases.end());
    failed_.erase(bundle->name);
    add(std::move(*bundle));
    ++taken;
  }
  return taken;
}

const ExpressionBundle* ExpressionLibrary::find(std::string_view name, std::string* reason) const {
  const std::string key = detail::lower(name);
  if (const auto it = index_.find(key); it != index_.end()) return &bundles_[it->second];
  if (reason != nullptr) {
    if (const auto f = failed_.find(key); f != failed_.end()) {
      *reason = "expression \"" + std::string(name) + "\" could not be read: " + f->second;
    } else {
      std::string known;
      for (const auto& n : names()) known += (known.empty() ? "" : ", ") + n;
      *reason = "no expression named \"" + std::string(name) + "\"" +
                (known.empty() ? std::string(" (no expressions loaded)") : " (known: " + known + ")");
    }
  }
  return nullptr;
}

std::optional<ExpressionValue> ExpressionLibrary::evaluate(std::string_view name, float amount,
                                                           AnsMode mode) const {
  const ExpressionBundle* bundle = find(name);
  if (bundle == nullptr) return std::nullopt;
  return evaluate_bundle(*bundle, amount, mode);
}

std::vector<std::string> ExpressionLibrary::names() const {
  std::set<std::string> out;
  for (const auto& [key, index] : index_) {
    if (bundles_[index].name == key) out.insert(key);
  }
  return {out.begin(), out.end()};
}

}  // namespace vagus
