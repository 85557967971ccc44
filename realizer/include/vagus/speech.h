// Speech synthesis and lip-sync: text -> audio, word/phoneme/sync-mark timing, visemes and
// the mouth Action Units that follow them.
//
// Pure functions of their input, with one exception documented on SpeechSynthesizer: the
// synthesiser (espeak-ng) is a process-wide library with global state, so every synthesis
// runs under one process-wide mutex. Everything else here (visemes, coarticulation, blending,
// WAV, chunking) is stateless and thread-safe. Times are seconds from the start of the
// utterance's audio. The realizer clock is not touched: the caller places the utterance.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/bml/ast.h"
#include "vagus/face_state.h"

namespace vagus::speech {

// ---- Limits (documented in docs/SPEECH.md) ----------------------------------------------
inline constexpr std::size_t kMaxSpeechTokens = 4096;      // more: the rest dropped + warning
inline constexpr std::size_t kMaxSpeechTextBytes = 64u << 10;  // SSML text sent to espeak-ng
inline constexpr int kMinRateWpm = 80;    // espeakRATE_MINIMUM; lower rates are clamped
inline constexpr int kMaxRateWpm = 450;   // espeakRATE_MAXIMUM; higher rates are clamped
inline constexpr int kDefaultRateWpm = 175;
inline constexpr int kMinPitch = 0;       // espeak-ng base pitch scale 0..100, 50 = voice's own
inline constexpr int kMaxPitch = 100;
inline constexpr int kDefaultPitch = 50;
inline constexpr const char* kDefaultVoice = "en";
inline constexpr int kSynthBufferMs = 40;  // espeak-ng audio buffer: the streaming granularity
inline constexpr std::size_t kUtteranceCacheSize = 32;  // recent utterances kept for reuse
// Audio of one utterance: synthesis stops there (the rest is not spoken, with a warning), so
// that one long text can neither take gigabytes (PCM16 at 22050 Hz: 2.6 MB a minute, and its
// phoneme events) nor hold the synthesiser for long. Two minutes is a long paragraph; longer
// speech goes in several blocks.
inline constexpr double kMaxUtteranceSeconds = 120.0;
// Audio samples the utterance cache may hold in all (bytes); an utterance alone above it is
// not kept. 32 long utterances would otherwise stay in memory for good.
inline constexpr std::size_t kUtteranceCacheBytes = 32u << 20;

// ---- Visemes ---------------------------------------------------------------------------
// The 15-viseme set common to real-time lip-sync (MPEG-4 / Oculus style).
enum class Viseme : std::uint8_t { sil, PP, FF, TH, DD, kk, CH, SS, nn, RR, aa, E, ih, oh, ou };
inline constexpr int kVisemeCount = 15;
const char* viseme_name(Viseme v);

// Maps one espeak-ng phoneme mnemonic ("p", "A:", "aI", "tS", "_:", ...) to its viseme.
// Exact table first, then a rule on the leading symbol, so every language's mnemonics map.
Viseme phoneme_to_viseme(std::string_view mnemonic);

// The mouth Action Units driven by speech, in kMouthActionUnits order.
//   AU10 upper lip raiser, AU16 lower lip depressor (F/V teeth-lip contact), AU18 lip pucker,
//   AU20 lip stretcher (spread vowels), AU22 lip funneler, AU23 lip tightener,
//   AU24 lip presser (bilabial closure), AU25 lips part, AU26 jaw drop, AU27 mouth stretch.
inline constexpr int kMouthAuCount = 10;
inline constexpr std::array<int, kMouthAuCount> kMouthActionUnits = {10, 16, 18, 20, 22,
                                                                     23, 24, 25, 26, 27};
using MouthAuWeights = std::array<float, kMouthAuCount>;

// Viseme -> mouth AU targets (0..1), kMouthActionUnits order.
const MouthAuWeights& viseme_action_units(Viseme v);

// The same visemes for ARKit-named rigs (ICT-FaceKit spelling: jawOpen, mouthClose,
// mouthFunnel, mouthPucker, mouthPress_L/_R, mouthStretch_L/_R, ...).
inline constexpr int kArkitMouthShapeCount = 13;
extern const std::array<const char*, kArkitMouthShapeCount> kArkitMouthShapes;
using ArkitWeights = std::array<float, kArkitMouthShapeCount>;
const ArkitWeights& viseme_arkit_weights(Viseme v);

// Cohen-Massaro dominance parameters of a viseme: how strongly and how far its target pulls
// the mouth. Bilabials and labiodentals dominate (the lips must close / touch the teeth);
// tongue-internal consonants barely constrain the lips, so neighbouring vowels shape them.
struct Dominance {
  float magnitude = 1.0f;     // alpha: peak dominance
  float anticipation = 1.0f;  // theta before the centre, per half-duration (larger: narrower)
  float carryover = 1.0f;     // theta after the centre
};
const Dominance& viseme_dominance(Viseme v);

// ---- Utterance -------------------------------------------------------------------------
struct TimedWord {
  std::string text;        // the speech token as given
  std::size_t token = 0;   // index in SpeechRequest::tokens
  double start = 0.0, end = 0.0;
};

struct TimedPhoneme {
  std::string mnemonic;  // espeak-ng phoneme mnemonic; "_", "_:" ... are pauses
  double start = 0.0, end = 0.0;
  Viseme viseme = Viseme::sil;
};

struct SyncMark {
  std::string id;     // the BML <sync id>
  double time = 0.0;  // from the synthesiser's mark event
};

struct VisemeKey {
  Viseme viseme = Viseme::sil;
  double start = 0.0, end = 0.0;  // the phoneme segment it comes from
};

struct SpeechUtterance {
  int sampleRate = 0;                 // Hz (espeak-ng: 22050)
  std::vector<std::int16_t> samples;  // mono PCM16
  double duration = 0.0;              // samples.size() / sampleRate
  std::vector<TimedWord> words;       // in token order, non-overlapping
  std::vector<TimedPhoneme> phonemes; // in time order, non-overlapping (gaps at word edges)
  std::vector<SyncMark> marks;        // one per <sync> token, in token order
  std::vector<VisemeKey> visemes;     // one per phoneme, adjacent equal visemes merged
  std::string voice;                  // the voice actually used
  std::vector<std::string> warnings;  // fallbacks and truncations, human-readable
};

struct SpeechRequest {
  std::vector<bml::SpeechToken> tokens;
  std::string voice = kDefaultVoice;  // espeak-ng voice or language: "en", "en-us", "fr", ...
  int rateWpm = kDefaultRateWpm;
  int pitch = kDefaultPitch;
};

// Whitespace-separated words, with "<sync id>" written as "#id" (convenience for tools/tests).
std::vector<bml::SpeechToken> tokens_from_text(std::string_view text);

// The SSML document sent to espeak-ng, and the code-point range of every token in it.
struct SsmlText {
  std::string text;
  std::vector<std::pair<int, int>> tokenRange;  // 1-based [first, last] code points of each
                                                // token (its <mark> for a sync); {0,0}: absent
  std::size_t tokensUsed = 0;  // tokens that fit kMaxSpeechTokens and kMaxSpeechTextBytes
};
SsmlText build_ssml(const std::vector<bml::SpeechToken>& tokens);

// A piece of audio delivered while synthesis runs (for streaming).
struct PcmChunk {
  double start = 0.0;         // seconds from the utterance start
  std::size_t firstSample = 0;
  std::vector<std::int16_t> samples;
};

// espeak-ng in synchronous mode. espeak-ng keeps its voice, parameters and callback in
// process-wide state, so every instance shares one library initialisation (done once, on
// first use) and one mutex: concurrent synthesize() calls from any threads are serialised,
// never interleaved.
// Determinism: espeak-ng 1.51 carries wave-generator state (pitch flutter phase) from one
// utterance to the next, so a fresh synthesis of the same text can differ by a few samples
// and a few milliseconds of timing depending on what was said before. The synthesiser keeps
// the last kUtteranceCacheSize utterances and answers an equal request (same tokens, voice,
// rate, pitch) with the identical utterance; a process that replays the same requests in the
// same order gets identical results even beyond the cache.
class SpeechSynthesizer {
 public:
  SpeechSynthesizer();

  // False when espeak-ng could not be initialised (no data files); synthesize() then returns
  // a silent, zero-length utterance with a warning.
  bool available() const;
  int sample_rate() const;

  SpeechUtterance synthesize(const SpeechRequest& request) const;

  // As synthesize(), also handing each audio chunk to `on_chunk` as soon as espeak-ng has
  // produced it (on the calling thread, inside the lock: keep it short).
  // A cached utterance is streamed at once, in kSynthBufferMs chunks.
  SpeechUtterance synthesize(const SpeechRequest& request,
                             const std::function<void(const PcmChunk&)>& on_chunk) const;

  // Forgets the kept utterances (process-wide), e.g. to measure fresh synthesis.
  static void clear_cache();
};

// ---- Lip-sync --------------------------------------------------------------------------
struct MouthPose {
  MouthAuWeights weights{};  // kMouthActionUnits order, 0..1
  float activity = 0.0f;     // 0..1: how much speech owns the mouth now (ramps at the edges)
  float lipClosure = 0.0f;   // 0..1: bilabial closure (AU24-led), drives corner attenuation

  float au(int actionUnit) const;  // weight of one AU number (0 if not a mouth AU)
};

// Coarticulation time constants (docs/SPEECH.md).
inline constexpr double kActivityRamp = 0.12;    // s: speech takes/returns the mouth
inline constexpr double kDominanceReach = 0.25;  // s: phonemes further away have no pull
inline constexpr double kInertia = 0.015;        // s: sigma of the articulator low-pass

// The mouth at time t (seconds from the utterance start): Cohen-Massaro blend of the viseme
// targets of the phonemes around t. Continuous in t; zero before the first and after the last
// speech sound (outside the activity ramps).
MouthPose sample_mouth(const SpeechUtterance& utterance, double t);

// The ARKit-named variant of sample_mouth (same dominance blend over viseme_arkit_weights).
ArkitWeights sample_mouth_arkit(const SpeechUtterance& utterance, double t);

// Blending speech with expression on the same face (docs/SPEECH.md, "Blending rule"):
//  - speech owns jaw and lip aperture/shape AU16 AU18 AU22 AU23 AU24 AU25 AU26 AU27:
//      out = lerp(expression, speech, activity)
//  - AU10 and AU20 combine by max (they are also expressive: disgust, fear)
//  - lip-corner AUs of the expression (AU12 AU13 AU14 AU15) are attenuated while the lips
//    close: out = expression * (1 - kCornerAttenuation * lipClosure * activity)
//  - every other AU is left as the expression set it.
inline constexpr float kCornerAttenuation = 0.6f;
void blend_mouth(ActionUnits& face, const MouthPose& mouth);

// ---- Audio helpers ---------------------------------------------------------------------
// RIFF/WAVE, PCM16 mono, 44-byte header.
std::vector<std::uint8_t> encode_wav(const std::vector<std::int16_t>& samples, int sampleRate);
bool write_wav(const std::string& path, const SpeechUtterance& utterance);

// Consecutive chunks of at most chunkSeconds (>0; otherwise one chunk), timestamped.
std::vector<PcmChunk> split_pcm(const SpeechUtterance& utterance, double chunkSeconds);

}  // namespace vagus::speech
