// Phoneme -> viseme mapping and the viseme target tables (docs/SPEECH.md, "Tables").
#include <string_view>

#include "vagus/speech.h"

namespace vagus::speech {
namespace {

struct PhonemeEntry {
  std::string_view mnemonic;
  Viseme viseme;
};

// espeak-ng mnemonics (English and the commonest of other languages), exact matches.
// Diphthongs take the viseme of their first, longer element.
constexpr PhonemeEntry kPhonemeTable[] = {
    // bilabials, labiodentals, dentals
    {"p", Viseme::PP}, {"b", Viseme::PP}, {"m", Viseme::PP}, {"f", Viseme::FF},
    {"v", Viseme::FF}, {"T", Viseme::TH}, {"D", Viseme::TH},
    // alveolar stops and laterals
    {"t", Viseme::DD}, {"d", Viseme::DD}, {"t#", Viseme::DD}, {"d#", Viseme::DD},
    {"l", Viseme::nn}, {"L", Viseme::nn}, {"l/", Viseme::nn}, {"l^", Viseme::nn},
    {"n", Viseme::nn}, {"n^", Viseme::nn}, {"N", Viseme::kk},
    // velars, glottals
    {"k", Viseme::kk}, {"g", Viseme::kk}, {"x", Viseme::kk}, {"h", Viseme::kk},
    {"?", Viseme::kk}, {"Q", Viseme::kk},
    // postalveolars and affricates
    {"S", Viseme::CH}, {"Z", Viseme::CH}, {"tS", Viseme::CH}, {"dZ", Viseme::CH},
    {"s", Viseme::SS}, {"z", Viseme::SS}, {"ts", Viseme::SS}, {"dz", Viseme::SS},
    // rhotics and glides
    {"r", Viseme::RR}, {"r-", Viseme::RR}, {"R", Viseme::RR}, {"*", Viseme::DD},
    {"j", Viseme::ih}, {"w", Viseme::ou}, {"H", Viseme::ou},
    // open vowels
    {"a", Viseme::aa}, {"a#", Viseme::aa}, {"A:", Viseme::aa}, {"A@", Viseme::aa},
    {"A", Viseme::aa}, {"aI", Viseme::aa}, {"aU", Viseme::aa}, {"V", Viseme::aa},
    {"a~", Viseme::aa}, {"A~", Viseme::aa},
    // mid-front and central vowels
    {"E", Viseme::E}, {"e", Viseme::E}, {"e@", Viseme::E}, {"eI", Viseme::E},
    {"E~", Viseme::E}, {"@", Viseme::E}, {"@2", Viseme::E}, {"@5", Viseme::E},
    {"@L", Viseme::nn}, {"3", Viseme::RR}, {"3:", Viseme::RR},
    // close front vowels
    {"i", Viseme::ih}, {"i:", Viseme::ih}, {"i@", Viseme::ih}, {"i@3", Viseme::ih},
    {"I", Viseme::ih}, {"I#", Viseme::ih}, {"I2", Viseme::ih}, {"y", Viseme::ou},
    {"Y", Viseme::oh},
    // back rounded vowels
    {"0", Viseme::oh}, {"O", Viseme::oh}, {"O:", Viseme::oh}, {"O@", Viseme::oh},
    {"OI", Viseme::oh}, {"o", Viseme::oh}, {"oU", Viseme::oh}, {"o@", Viseme::oh},
    {"O~", Viseme::oh}, {"W", Viseme::oh}, {"W~", Viseme::oh},
    {"u", Viseme::ou}, {"u:", Viseme::ou}, {"U", Viseme::ou}, {"U@", Viseme::ou},
};

// AU targets, kMouthActionUnits order: AU10 AU16 AU18 AU20 AU22 AU23 AU24 AU25 AU26 AU27.
constexpr std::array<MouthAuWeights, kVisemeCount> kVisemeAus = {{
    /* sil */ {0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f},
    /* PP  */ {0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.30f, 0.60f, 0.00f, 0.00f, 0.00f},
    /* FF  */ {0.40f, 0.20f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.30f, 0.10f, 0.00f},
    /* TH  */ {0.10f, 0.10f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.45f, 0.25f, 0.00f},
    /* DD  */ {0.05f, 0.05f, 0.00f, 0.10f, 0.00f, 0.00f, 0.00f, 0.40f, 0.20f, 0.00f},
    /* kk  */ {0.00f, 0.05f, 0.00f, 0.05f, 0.00f, 0.00f, 0.00f, 0.40f, 0.30f, 0.00f},
    /* CH  */ {0.15f, 0.10f, 0.15f, 0.00f, 0.55f, 0.00f, 0.00f, 0.40f, 0.15f, 0.00f},
    /* SS  */ {0.05f, 0.05f, 0.00f, 0.35f, 0.00f, 0.00f, 0.00f, 0.30f, 0.10f, 0.00f},
    /* nn  */ {0.00f, 0.00f, 0.00f, 0.10f, 0.00f, 0.00f, 0.00f, 0.30f, 0.15f, 0.00f},
    /* RR  */ {0.00f, 0.00f, 0.25f, 0.00f, 0.35f, 0.00f, 0.00f, 0.30f, 0.15f, 0.00f},
    /* aa  */ {0.00f, 0.10f, 0.00f, 0.05f, 0.00f, 0.00f, 0.00f, 0.80f, 0.70f, 0.15f},
    /* E   */ {0.05f, 0.10f, 0.00f, 0.30f, 0.00f, 0.00f, 0.00f, 0.60f, 0.40f, 0.00f},
    /* ih  */ {0.05f, 0.05f, 0.00f, 0.45f, 0.00f, 0.00f, 0.00f, 0.45f, 0.20f, 0.00f},
    /* oh  */ {0.00f, 0.00f, 0.30f, 0.00f, 0.40f, 0.00f, 0.00f, 0.60f, 0.45f, 0.00f},
    /* ou  */ {0.00f, 0.00f, 0.60f, 0.00f, 0.40f, 0.00f, 0.00f, 0.35f, 0.20f, 0.00f},
}};

// ARKit/ICT shapes, kArkitMouthShapes order.
constexpr std::array<ArkitWeights, kVisemeCount> kVisemeArkit = {{
    //          jaw  close funnel pucker pressL pressR strL strR upL  upR  lowL lowR rollLo
    /* sil */ {0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f},
    /* PP  */ {0.05f, 0.05f, 0.00f, 0.00f, 0.55f, 0.55f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.15f},
    /* FF  */ {0.10f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.30f, 0.30f, 0.00f, 0.00f, 0.55f},
    /* TH  */ {0.20f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.10f, 0.10f, 0.15f, 0.15f, 0.00f},
    /* DD  */ {0.18f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.10f, 0.10f, 0.05f, 0.05f, 0.10f, 0.10f, 0.00f},
    /* kk  */ {0.25f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.05f, 0.05f, 0.00f, 0.00f, 0.10f, 0.10f, 0.00f},
    /* CH  */ {0.12f, 0.00f, 0.55f, 0.15f, 0.00f, 0.00f, 0.00f, 0.00f, 0.15f, 0.15f, 0.10f, 0.10f, 0.00f},
    /* SS  */ {0.08f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.35f, 0.35f, 0.05f, 0.05f, 0.05f, 0.05f, 0.00f},
    /* nn  */ {0.12f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.10f, 0.10f, 0.00f, 0.00f, 0.05f, 0.05f, 0.00f},
    /* RR  */ {0.12f, 0.00f, 0.35f, 0.25f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f},
    /* aa  */ {0.65f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.05f, 0.05f, 0.00f, 0.00f, 0.20f, 0.20f, 0.00f},
    /* E   */ {0.40f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.30f, 0.30f, 0.05f, 0.05f, 0.15f, 0.15f, 0.00f},
    /* ih  */ {0.20f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.45f, 0.45f, 0.05f, 0.05f, 0.05f, 0.05f, 0.00f},
    /* oh  */ {0.40f, 0.00f, 0.45f, 0.30f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f},
    /* ou  */ {0.18f, 0.00f, 0.40f, 0.60f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f, 0.00f},
}};

// Cohen-Massaro parameters: {alpha, theta before, theta after}. Bilabials and labiodentals must
// reach their target (closure, teeth-lip contact): high alpha. Tongue-internal consonants
// leave the lips to their vowels: low alpha. Rounding anticipates (smaller theta before).
constexpr std::array<Dominance, kVisemeCount> kDominance = {{
    /* sil */ {0.50f, 1.5f, 1.5f},
    /* PP  */ {2.00f, 1.5f, 1.5f},
    /* FF  */ {1.50f, 1.5f, 1.5f},
    /* TH  */ {0.50f, 2.0f, 2.0f},
    /* DD  */ {0.25f, 2.5f, 2.5f},
    /* kk  */ {0.20f, 2.5f, 2.5f},
    /* CH  */ {0.60f, 1.5f, 2.0f},
    /* SS  */ {0.40f, 2.0f, 2.0f},
    /* nn  */ {0.25f, 2.5f, 2.5f},
    /* RR  */ {0.45f, 1.5f, 2.0f},
    /* aa  */ {0.60f, 1.2f, 1.2f},
    /* E   */ {0.55f, 1.2f, 1.2f},
    /* ih  */ {0.55f, 1.2f, 1.2f},
    /* oh  */ {0.60f, 0.9f, 1.2f},
    /* ou  */ {0.60f, 0.9f, 1.2f},
}};

constexpr std::array<const char*, kVisemeCount> kVisemeNames = {
    "sil", "PP", "FF", "TH", "DD", "kk", "CH", "SS", "nn", "RR", "aa", "E", "ih", "oh", "ou"};

Viseme viseme_by_leading_symbol(std::string_view m) {
  switch (m.front()) {
    case '_': case ';': case '%': case '=': case '\'': case ',': return Viseme::sil;
    case 'p': case 'b': case 'm': return Viseme::PP;
    case 'f': case 'v': return Viseme::FF;
    case 'T': case 'D': return Viseme::TH;
    case 't': case 'd': case '*': return Viseme::DD;
    case 'k': case 'g': case 'x': case 'h': case 'q': case 'G': case 'N': case 'X':
    case '?': case 'Q': return Viseme::kk;
    case 'S': case 'Z': case 'c': case 'J': case 'C': return Viseme::CH;
    case 's': case 'z': return Viseme::SS;
    case 'n': case 'l': case 'L': case 'B': return Viseme::nn;
    case 'r': case 'R': case '3': return Viseme::RR;
    case 'a': case 'A': case 'V': case '&': return Viseme::aa;
    case 'e': case 'E': case '@': return Viseme::E;
    case 'i': case 'I': case 'j': return Viseme::ih;
    case 'o': case 'O': case '0': case 'Y': case 'W': return Viseme::oh;
    case 'u': case 'U': case 'w': case 'y': case 'H': case 'M': return Viseme::ou;
    default: return Viseme::sil;
  }
}

}  // namespace

const std::array<const char*, kArkitMouthShapeCount> kArkitMouthShapes = {
    "jawOpen",        "mouthClose",       "mouthFunnel",      "mouthPucker",    "mouthPress_L",
    "mouthPress_R",   "mouthStretch_L",   "mouthStretch_R",   "mouthUpperUp_L", "mouthUpperUp_R",
    "mouthLowerDown_L", "mouthLowerDown_R", "mouthRollLower"};

const char* viseme_name(Viseme v) { return kVisemeNames[static_cast<std::size_t>(v)]; }

Viseme phoneme_to_viseme(std::string_view mnemonic) {
  if (mnemonic.empty()) return Viseme::sil;
  for (const PhonemeEntry& e : kPhonemeTable) {
    if (e.mnemonic == mnemonic) return e.viseme;
  }
  return viseme_by_leading_symbol(mnemonic);
}

const MouthAuWeights& viseme_action_units(Viseme v) {
  return kVisemeAus[static_cast<std::size_t>(v)];
}

const ArkitWeights& viseme_arkit_weights(Viseme v) {
  return kVisemeArkit[static_cast<std::size_t>(v)];
}

const Dominance& viseme_dominance(Viseme v) { return kDominance[static_cast<std::size_t>(v)]; }

}  // namespace vagus::speech
