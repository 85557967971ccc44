// Default durations and sync-point proportions of every behaviour type, the speech duration
// estimate, the faceLexeme table and the envelope shape. Emotion bundles, the appraisal table
// and clips are data (data/), read through their libraries. docs/TIMING.md shows the
// same figures as tables; keep both in step.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string>

#include "vagus/oculomotor.h"
#include "vagus/scheduler.h"

namespace vagus {

namespace {

using bml::BehaviourType;

// Head repetitions beyond the oculomotor system's limit are clamped.
constexpr int kMaxRepetition = kMaxHeadRepetitions;

// Speech estimate (see estimate_word_duration): a fixed articulation cost per word plus a
// cost per syllable, about 4.5 syllables per second in running speech, and pauses at
// punctuation.
constexpr double kWordBaseSeconds = 0.08;
constexpr double kSyllableSeconds = 0.17;
constexpr double kCommaPauseSeconds = 0.15;
constexpr double kSentencePauseSeconds = 0.35;

SyncLayout face_like(double duration, double attackPeak = 0.1, double relax = 0.9) {
  return {duration, {{"start", 0.0}, {"attackPeak", attackPeak}, {"relax", relax}, {"end", 1.0}}};
}
SyncLayout start_end(double duration) { return {duration, {{"start", 0.0}, {"end", 1.0}}}; }

int repetition_of(const bml::Behaviour& b) {
  auto it = b.attributes.find("repetition");
  if (it == b.attributes.end()) return 1;
  char* endp = nullptr;
  long v = std::strtol(it->second.c_str(), &endp, 10);
  if (endp == it->second.c_str()) return 1;
  return static_cast<int>(std::clamp<long>(v, 1, kMaxRepetition));
}

// Head: ready at 0.1 s, strokeStart at 0.2 s, then the extremes one lexeme period P apart
// from strokeStart + P/2, strokeEnd at the last extreme + P/2 (the layout the oculomotor
// system's head_stroke_times() expects), relax 0.1 s and end 0.3 s after strokeEnd.
SyncLayout head_layout(const bml::Behaviour& b) {
  const int repetition = repetition_of(b);
  auto it = b.attributes.find("lexeme");
  const std::string lex = it == b.attributes.end() ? std::string() : it->second;
  const HeadLexeme lexeme = lex == "SHAKE" ? HeadLexeme::Shake
                            : lex == "TILT" ? HeadLexeme::Tilt
                                            : HeadLexeme::Nod;
  const double period = head_gesture_default_period(lexeme);
  const double firstStroke = 0.2 + 0.5 * period;
  const double strokeEnd = firstStroke + (repetition - 0.5) * period;
  const double duration = strokeEnd + 0.3;
  SyncLayout l{duration, {}};
  l.syncs.emplace_back("start", 0.0);
  l.syncs.emplace_back("ready", 0.1 / duration);
  l.syncs.emplace_back("strokeStart", 0.2 / duration);
  for (int k = 1; k <= repetition; ++k) {
    std::string name = k == 1 ? "stroke" : "stroke:" + std::to_string(k);
    l.syncs.emplace_back(std::move(name), (firstStroke + (k - 1) * period) / duration);
  }
  l.syncs.emplace_back("strokeEnd", strokeEnd / duration);
  l.syncs.emplace_back("relax", (strokeEnd + 0.1) / duration);
  l.syncs.emplace_back("end", 1.0);
  return l;
}

double punctuation_pause(std::string_view word) {
  if (word.empty()) return 0.0;
  switch (word.back()) {
    case ',': case ';': case ':': return kCommaPauseSeconds;
    case '.': case '!': case '?': return kSentencePauseSeconds;
    default: return 0.0;
  }
}

SyncLayout speech_layout(const bml::Behaviour& b) {
  // Times of each token boundary; <sync> markers sit between words.
  std::vector<std::pair<std::string, double>> marks;
  double t = 0.0;
  for (const auto& token : b.speech) {
    if (token.kind == bml::SpeechToken::Kind::Sync) {
      marks.emplace_back(token.text, t);
    } else {
      // A token may hold several words when the parser keeps text runs whole.
      std::size_t i = 0;
      const std::string& s = token.text;
      while (i < s.size()) {
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
        std::size_t j = i;
        while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
        if (j > i) t += estimate_word_duration(std::string_view(s).substr(i, j - i));
        i = j;
      }
    }
  }
  SyncLayout l{t, {}};
  l.syncs.emplace_back("start", 0.0);
  for (auto& [name, at] : marks) {
    // A marker repeating a standard name or an earlier marker would be ambiguous: skip it.
    bool clash = name == "start" || name == "end";
    for (const auto& s : l.syncs) clash = clash || s.first == name;
    if (!clash) l.syncs.emplace_back(name, t > 0.0 ? at / t : 0.0);
  }
  l.syncs.emplace_back("end", 1.0);
  return l;
}

}  // namespace

int estimate_syllables(std::string_view word) {
  std::string w;
  for (char c : word) {
    if (std::isalpha(static_cast<unsigned char>(c))) {
      w.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    } else if (std::isdigit(static_cast<unsigned char>(c))) {
      w += "a";  // a digit is read as (at least) one syllable
    }
  }
  if (w.empty()) return 0;
  auto vowel = [](char c) { return c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u' || c == 'y'; };
  int groups = 0;
  bool inVowel = false;
  for (char c : w) {
    const bool v = vowel(c);
    if (v && !inVowel) ++groups;
    inVowel = v;
  }
  // Silent final e ("make", "time"), but not "-le" ("table") or "-ee".
  if (groups > 1 && w.size() > 2 && w.back() == 'e' && w[w.size() - 2] != 'l' &&
      !vowel(w[w.size() - 2])) {
    --groups;
  }
  return std::max(groups, 1);
}

double estimate_word_duration(std::string_view word) {
  const int syllables = estimate_syllables(word);
  if (syllables == 0) return punctuation_pause(word);
  return kWordBaseSeconds + kSyllableSeconds * syllables + punctuation_pause(word);
}

SyncLayout default_layout(const bml::Behaviour& b) {
  switch (b.type) {
    case BehaviourType::Face:
    case BehaviourType::FaceLexeme:
    case BehaviourType::FaceFacs: return face_like(1.0);
    case BehaviourType::FaceShift: return start_end(0.5);
    case BehaviourType::Gaze:
      return {2.0, {{"start", 0.0}, {"ready", 0.125}, {"relax", 0.875}, {"end", 1.0}}};
    case BehaviourType::GazeShift: return start_end(0.25);
    case BehaviourType::Head: return head_layout(b);
    case BehaviourType::HeadDirectionShift: return start_end(0.5);
    case BehaviourType::Gesture:
    case BehaviourType::Pointing:
      return {1.5,
              {{"start", 0.0}, {"ready", 0.2}, {"strokeStart", 0.3}, {"stroke", 0.5},
               {"strokeEnd", 0.6}, {"relax", 0.8}, {"end", 1.0}}};
    case BehaviourType::Posture:
      return {2.0, {{"start", 0.0}, {"ready", 0.25}, {"relax", 0.75}, {"end", 1.0}}};
    case BehaviourType::PostureShift: return start_end(1.0);
    case BehaviourType::Speech: return speech_layout(b);
    case BehaviourType::Wait: return start_end(1.0);
    case BehaviourType::Locomotion: return start_end(2.0);
    case BehaviourType::Ans: return face_like(2.0);
    case BehaviourType::AnsShift: return start_end(1.0);
    case BehaviourType::Effector: return face_like(2.0);
    case BehaviourType::EffectorShift: return start_end(1.0);
    case BehaviourType::Tears: return face_like(5.0);
    case BehaviourType::Emotion: return face_like(2.0);
    case BehaviourType::Light: return face_like(2.0);
    // Without its table or clip (the scheduler replaces these when it has them).
    case BehaviourType::Appraisal: return appraisal_layout(0.0);
    case BehaviourType::Animation: return face_like(1.0);
    case BehaviourType::Target: return start_end(0.0);
    case BehaviourType::LightShift: return start_end(1.0);
    case BehaviourType::TearsShift: return start_end(1.0);
  }
  return start_end(1.0);
}

std::optional<double> TimedBehaviour::sync(std::string_view name) const {
  for (const auto& s : syncs)
    if (s.name == name) return s.time;
  return std::nullopt;
}

std::vector<AuActivation> lexeme_action_units(std::string_view lexeme) {
  // BML 1.0 lexemes; left and right are the character's own.
  if (lexeme == "OBLIQUE_BROWS") return {{1, Side::Both, 1.0f}, {4, Side::Both, 0.5f}};
  if (lexeme == "RAISE_BROWS") return {{1, Side::Both, 1.0f}, {2, Side::Both, 1.0f}};
  if (lexeme == "RAISE_LEFT_BROW") return {{1, Side::Left, 1.0f}, {2, Side::Left, 1.0f}};
  if (lexeme == "RAISE_RIGHT_BROW") return {{1, Side::Right, 1.0f}, {2, Side::Right, 1.0f}};
  if (lexeme == "LOWER_BROWS") return {{4, Side::Both, 1.0f}};
  if (lexeme == "LOWER_LEFT_MOUTH_CORNER") return {{15, Side::Left, 1.0f}};
  if (lexeme == "LOWER_RIGHT_MOUTH_CORNER") return {{15, Side::Right, 1.0f}};
  if (lexeme == "LOWER_MOUTH_CORNERS") return {{15, Side::Both, 1.0f}};
  if (lexeme == "RAISE_LEFT_MOUTH_CORNER") return {{12, Side::Left, 1.0f}};
  if (lexeme == "RAISE_RIGHT_MOUTH_CORNER") return {{12, Side::Right, 1.0f}};
  if (lexeme == "RAISE_MOUTH_CORNERS") return {{12, Side::Both, 1.0f}};
  if (lexeme == "OPEN_MOUTH") return {{25, Side::Both, 1.0f}, {26, Side::Both, 1.0f}};
  if (lexeme == "OPEN_LIPS") return {{25, Side::Both, 1.0f}};
  if (lexeme == "WIDEN_EYES") return {{5, Side::Both, 1.0f}};
  if (lexeme == "CLOSE_EYES") return {{43, Side::Both, 1.0f}};
  return {};
}

double predicted_gaze_arrival(const Vec3f& from, const Vec3f& to, GazeInfluence influence,
                              const OculomotorOptions& options) {
  return predict_gaze_shift_duration(gaze_shift_amplitude(from, to, options), influence, options);
}

SyncLayout appraisal_layout(double minimumDuration) {
  // The checks' behaviours relax at the appraisal's relax: it may not come before the last
  // check has peaked, so the default stretches to cover the expansion.
  const double relax = std::max(0.9, minimumDuration + kAppraisalHoldSeconds);
  const double duration = std::max(1.0, relax + kAppraisalReleaseSeconds);
  return {duration, {{"start", 0.0}, {"attackPeak", 0.1 / duration}, {"relax", relax / duration},
                     {"end", 1.0}}};
}

double smoothstep01(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

double envelope(const TimedBehaviour& b, double t) {
  if (b.syncs.empty()) return 0.0;
  const double start = b.start(), end = b.end();
  if (t < start || t > end) return 0.0;
  // attackPeak/relax (face-like), else ready/relax (gaze, posture), else the whole span.
  double peak = b.sync("attackPeak").value_or(b.sync("ready").value_or(start));
  double relax = b.sync("relax").value_or(end);
  if (t < peak) return smoothstep01((t - start) / (peak - start));
  if (t <= relax) return 1.0;
  return 1.0 - smoothstep01((t - relax) / (end - relax));
}

}  // namespace vagus
