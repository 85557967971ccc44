// SpeechSynthesizer over espeak-ng (synchronous mode, library use).
//
// espeak-ng keeps its voice, parameters and synth callback in process-wide globals, so the
// library is initialised once (std::call_once) and every synthesis holds one process-wide
// mutex from voice selection to the last callback.
#include <espeak-ng/speak_lib.h>

#include <algorithm>
#include <cmath>
#include <list>
#include <mutex>
#include <string>
#include <utility>

#include "vagus/speech.h"

namespace vagus::speech {
namespace {

struct RawEvent {
  espeak_EVENT_TYPE type = espeakEVENT_LIST_TERMINATED;
  int textPosition = 0;  // 1-based code point in the SSML text
  int audioMs = 0;
  std::string name;      // mark name or phoneme mnemonic
};

// What the callback fills while espeak_Synth runs (only ever one, under the mutex).
struct SynthRun {
  std::vector<std::int16_t> samples;
  std::vector<RawEvent> events;
  const std::function<void(const PcmChunk&)>* onChunk = nullptr;
  int sampleRate = 0;
  std::size_t maxSamples = 0;  // kMaxUtteranceSeconds of audio
  bool cut = false;            // synthesis stopped at maxSamples
};

// espeak-ng 1.51 keeps wave-generator state (pitch flutter phase, gain control) across
// utterances, so a repeated request would come out a few samples and milliseconds different.
// Recent utterances are therefore kept, keyed by everything that determines them: an equal
// request is answered with the identical utterance.
struct CacheEntry {
  std::string key;
  SpeechUtterance utterance;
};

struct Library {
  std::mutex mutex;
  std::once_flag once;
  int sampleRate = -1;       // -1: initialisation failed
  std::string currentVoice;  // voice last set, to skip reloading it
  SynthRun* run = nullptr;
  std::list<CacheEntry> cache;  // most recently used first, at most kUtteranceCacheSize
  std::size_t cacheBytes = 0;   // their samples, at most kUtteranceCacheBytes
};

Library& library() {
  static Library lib;
  return lib;
}

int synth_callback(short* wav, int count, espeak_EVENT* events) {
  SynthRun* run = library().run;
  if (run == nullptr) return 1;  // not ours: abort
  if (run->cut) return 1;
  if (wav != nullptr && count > 0) {
    const std::size_t first = run->samples.size();
    if (first + static_cast<std::size_t>(count) > run->maxSamples) {
      // Stop here: returning 1 makes espeak-ng abandon the rest of the text.
      count = static_cast<int>(run->maxSamples - std::min(first, run->maxSamples));
      run->cut = true;
    }
    run->samples.insert(run->samples.end(), wav, wav + count);
    if (count > 0 && run->onChunk != nullptr && *run->onChunk) {
      PcmChunk chunk;
      chunk.firstSample = first;
      chunk.start = static_cast<double>(first) / run->sampleRate;
      chunk.samples.assign(wav, wav + count);
      (*run->onChunk)(chunk);
    }
  }
  for (espeak_EVENT* e = events; e != nullptr && e->type != espeakEVENT_LIST_TERMINATED; ++e) {
    RawEvent r;
    r.type = e->type;
    r.textPosition = e->text_position;
    r.audioMs = e->audio_position;
    if (e->type == espeakEVENT_MARK && e->id.name != nullptr) {
      r.name = e->id.name;
    } else if (e->type == espeakEVENT_PHONEME) {
      // Zero-terminated unless the mnemonic fills all 8 bytes.
      std::size_t len = 0;
      while (len < sizeof(e->id.string) && e->id.string[len] != '\0') ++len;
      r.name.assign(e->id.string, len);
    }
    run->events.push_back(std::move(r));
  }
  return run->cut ? 1 : 0;
}

void initialise(Library& lib) {
  const int rate = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, kSynthBufferMs, nullptr,
                                     espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_DONT_EXIT);
  lib.sampleRate = rate > 0 ? rate : -1;
  if (lib.sampleRate > 0) espeak_SetSynthCallback(synth_callback);
}

// Appends `text` with invalid UTF-8 bytes and control characters turned into spaces and the
// XML specials escaped; returns the number of code points written.
int append_clean(std::string& out, std::string_view text) {
  int codePoints = 0;
  std::size_t i = 0;
  while (i < text.size()) {
    const auto b = static_cast<unsigned char>(text[i]);
    std::size_t len = b < 0x80 ? 1 : (b >> 5) == 0x6 ? 2 : (b >> 4) == 0xE ? 3 : (b >> 3) == 0x1E ? 4 : 0;
    bool valid = len > 0 && i + len <= text.size();
    for (std::size_t k = 1; valid && k < len; ++k) {
      valid = (static_cast<unsigned char>(text[i + k]) & 0xC0) == 0x80;
    }
    if (!valid) {
      out += ' ';
      ++codePoints;
      ++i;
      continue;
    }
    if (len == 1) {
      const char c = static_cast<char>(b);
      if (b < 0x20 || b == 0x7F) { out += ' '; codePoints += 1; }
      else if (c == '&') { out += "&amp;"; codePoints += 5; }
      else if (c == '<') { out += "&lt;"; codePoints += 4; }
      else if (c == '>') { out += "&gt;"; codePoints += 4; }
      else { out += c; codePoints += 1; }
    } else {
      out.append(text.substr(i, len));
      ++codePoints;
    }
    i += len;
  }
  return codePoints;
}

bool is_blank(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
  });
}

bool plausible_voice_name(std::string_view v) {
  if (v.empty() || v.size() > 64) return false;
  return std::all_of(v.begin(), v.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           c == '-' || c == '_' || c == '+' || c == '/';
  });
}

// Sets the voice (by name, then by language); falls back to kDefaultVoice with a warning.
std::string select_voice(Library& lib, const std::string& requested,
                         std::vector<std::string>& warnings) {
  const std::string wanted = requested.empty() ? std::string(kDefaultVoice) : requested;
  if (wanted == lib.currentVoice) return wanted;
  if (plausible_voice_name(wanted)) {
    if (espeak_SetVoiceByName(wanted.c_str()) == EE_OK) {
      lib.currentVoice = wanted;
      return wanted;
    }
    espeak_VOICE props{};
    props.languages = wanted.c_str();
    if (espeak_SetVoiceByProperties(&props) == EE_OK) {
      lib.currentVoice = wanted;
      return wanted;
    }
  }
  warnings.push_back("unknown voice '" + wanted + "', using '" + kDefaultVoice + "'");
  // Set it again even if current: a failed lookup may have left a partial voice behind.
  espeak_SetVoiceByName(kDefaultVoice);
  lib.currentVoice = kDefaultVoice;
  return kDefaultVoice;
}

double ms(int v) { return static_cast<double>(v) / 1000.0; }

// Turns the raw event stream into words, phonemes and marks.
void interpret(const SsmlText& ssml, const SpeechRequest& request,
               const std::vector<RawEvent>& events, SpeechUtterance& u) {
  const double duration = u.duration;
  auto clampT = [&](double t) { return std::clamp(t, 0.0, duration); };

  // Word and clause boundaries bound the phonemes: espeak-ng inserts short unvoiced gaps at
  // word edges that belong to neither neighbour.
  std::vector<int> boundaries;
  for (const RawEvent& e : events) {
    if (e.type == espeakEVENT_WORD || e.type == espeakEVENT_END) boundaries.push_back(e.audioMs);
  }
  std::sort(boundaries.begin(), boundaries.end());

  std::vector<std::size_t> phonemeEvents;
  for (std::size_t i = 0; i < events.size(); ++i) {
    if (events[i].type == espeakEVENT_PHONEME) phonemeEvents.push_back(i);
  }
  for (std::size_t k = 0; k < phonemeEvents.size(); ++k) {
    const RawEvent& e = events[phonemeEvents[k]];
    double end = duration;
    if (k + 1 < phonemeEvents.size()) end = ms(events[phonemeEvents[k + 1]].audioMs);
    const auto next = std::upper_bound(boundaries.begin(), boundaries.end(), e.audioMs);
    if (next != boundaries.end()) end = std::min(end, ms(*next));
    TimedPhoneme p;
    p.mnemonic = e.name;
    p.start = clampT(ms(e.audioMs));
    p.end = std::max(p.start, clampT(end));
    if (!u.phonemes.empty()) p.start = std::max(p.start, u.phonemes.back().end);
    p.end = std::max(p.end, p.start);
    p.viseme = phoneme_to_viseme(p.mnemonic);
    if (p.end > p.start) u.phonemes.push_back(std::move(p));
  }

  // Words: each WORD event goes to the token whose text range holds its text position.
  const std::size_t used = ssml.tokensUsed;
  auto token_of = [&](int pos) -> std::ptrdiff_t {
    std::ptrdiff_t best = -1;
    for (std::size_t t = 0; t < used; ++t) {
      if (request.tokens[t].kind != bml::SpeechToken::Kind::Word) continue;
      const auto [first, last] = ssml.tokenRange[t];
      if (first == 0) continue;
      if (pos >= first && pos <= last) return static_cast<std::ptrdiff_t>(t);
      if (first <= pos) best = static_cast<std::ptrdiff_t>(t);
    }
    return best;
  };
  struct Span { double start = -1.0, end = -1.0; };
  std::vector<Span> spans(used);
  std::vector<std::size_t> wordEvents;
  for (std::size_t i = 0; i < events.size(); ++i) {
    if (events[i].type == espeakEVENT_WORD) wordEvents.push_back(i);
  }
  for (std::size_t k = 0; k < wordEvents.size(); ++k) {
    const RawEvent& w = events[wordEvents[k]];
    const double start = ms(w.audioMs);
    double limit = duration + 1.0;
    const auto next = std::upper_bound(boundaries.begin(), boundaries.end(), w.audioMs);
    if (next != boundaries.end()) limit = ms(*next);
    double end = start;
    for (const TimedPhoneme& p : u.phonemes) {
      if (p.start >= start && p.start < limit && p.viseme != Viseme::sil) end = p.end;
    }
    const std::ptrdiff_t t = token_of(w.textPosition);
    if (t < 0) continue;
    Span& s = spans[static_cast<std::size_t>(t)];
    if (s.start < 0.0 || start < s.start) s.start = start;
    s.end = std::max(s.end, end);
  }
  double cursor = 0.0;
  for (std::size_t t = 0; t < used; ++t) {
    if (request.tokens[t].kind != bml::SpeechToken::Kind::Word || ssml.tokenRange[t].first == 0) {
      continue;
    }
    TimedWord w;
    w.text = request.tokens[t].text;
    w.token = t;
    // A token espeak-ng did not voice (punctuation only) is a zero-length word at the cursor.
    w.start = spans[t].start < 0.0 ? cursor : std::max(cursor, clampT(spans[t].start));
    w.end = spans[t].start < 0.0 ? w.start : std::max(w.start, clampT(spans[t].end));
    cursor = w.end;
    u.words.push_back(std::move(w));
  }

  // Marks: exact times from the synthesiser's mark events.
  for (std::size_t t = 0; t < request.tokens.size(); ++t) {
    if (request.tokens[t].kind != bml::SpeechToken::Kind::Sync) continue;
    SyncMark m;
    m.id = request.tokens[t].text;
    const std::string name = "m" + std::to_string(t);
    bool found = false;
    for (const RawEvent& e : events) {
      if (e.type == espeakEVENT_MARK && e.name == name) {
        m.time = clampT(ms(e.audioMs));
        found = true;
        break;
      }
    }
    if (!found) {
      // Not voiced (dropped by the limits, or no mark event): end of the last word before it.
      double before = 0.0;
      for (const TimedWord& w : u.words) {
        if (w.token < t) before = w.end;
      }
      m.time = before;
      if (t < used) u.warnings.push_back("no mark event for <sync id=\"" + m.id + "\">");
    }
    u.marks.push_back(std::move(m));
  }

  for (const TimedPhoneme& p : u.phonemes) {
    if (!u.visemes.empty() && u.visemes.back().viseme == p.viseme &&
        u.visemes.back().end == p.start) {
      u.visemes.back().end = p.end;
    } else {
      u.visemes.push_back({p.viseme, p.start, p.end});
    }
  }
}

}  // namespace

std::vector<bml::SpeechToken> tokens_from_text(std::string_view text) {
  std::vector<bml::SpeechToken> tokens;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\n')) ++i;
    std::size_t j = i;
    while (j < text.size() && text[j] != ' ' && text[j] != '\t' && text[j] != '\n') ++j;
    if (j > i) {
      const std::string_view word = text.substr(i, j - i);
      if (word.size() > 1 && word.front() == '#') {
        tokens.push_back({bml::SpeechToken::Kind::Sync, std::string(word.substr(1))});
      } else {
        tokens.push_back({bml::SpeechToken::Kind::Word, std::string(word)});
      }
    }
    i = j;
  }
  return tokens;
}

SsmlText build_ssml(const std::vector<bml::SpeechToken>& tokens) {
  SsmlText out;
  out.text = "<speak>";
  int pos = 7;  // code points written so far
  const std::string close = "</speak>";
  out.tokenRange.assign(tokens.size(), {0, 0});
  const std::size_t n = std::min(tokens.size(), kMaxSpeechTokens);
  for (std::size_t t = 0; t < n; ++t) {
    const bml::SpeechToken& token = tokens[t];
    std::string piece = " ";
    int count = 1;
    if (token.kind == bml::SpeechToken::Kind::Sync) {
      const std::string mark = "<mark name=\"m" + std::to_string(t) + "\"/>";
      piece += mark;
      count += static_cast<int>(mark.size());
    } else {
      if (is_blank(token.text)) {
        out.tokensUsed = t + 1;
        continue;
      }
      count += append_clean(piece, token.text);
    }
    if (out.text.size() + piece.size() + close.size() > kMaxSpeechTextBytes) break;
    out.text += piece;
    out.tokenRange[t] = {pos + 2, pos + count};
    pos += count;
    out.tokensUsed = t + 1;
  }
  out.text += close;
  return out;
}

SpeechSynthesizer::SpeechSynthesizer() {
  Library& lib = library();
  std::call_once(lib.once, [&] {
    std::lock_guard<std::mutex> lock(lib.mutex);
    initialise(lib);
  });
}

bool SpeechSynthesizer::available() const { return library().sampleRate > 0; }

int SpeechSynthesizer::sample_rate() const { return std::max(0, library().sampleRate); }

SpeechUtterance SpeechSynthesizer::synthesize(const SpeechRequest& request) const {
  return synthesize(request, {});
}

SpeechUtterance SpeechSynthesizer::synthesize(
    const SpeechRequest& request, const std::function<void(const PcmChunk&)>& on_chunk) const {
  Library& lib = library();
  SpeechUtterance u;
  u.sampleRate = sample_rate();
  u.voice = request.voice.empty() ? std::string(kDefaultVoice) : request.voice;

  const SsmlText ssml = build_ssml(request.tokens);
  if (ssml.tokensUsed < request.tokens.size()) {
    u.warnings.push_back("speech text too long: " +
                         std::to_string(request.tokens.size() - ssml.tokensUsed) +
                         " tokens not spoken");
  }
  bool anyWord = false;
  for (std::size_t t = 0; t < ssml.tokensUsed; ++t) {
    anyWord = anyWord || (request.tokens[t].kind == bml::SpeechToken::Kind::Word &&
                          ssml.tokenRange[t].first != 0);
  }
  if (!available()) {
    u.warnings.push_back("espeak-ng could not be initialised: speech is silent");
  }
  if (!available() || !anyWord) {
    interpret(ssml, request, {}, u);
    return u;
  }
  std::lock_guard<std::mutex> lock(lib.mutex);
  u.voice = select_voice(lib, request.voice, u.warnings);
  const int rate = std::clamp(request.rateWpm, kMinRateWpm, kMaxRateWpm);
  const int pitch = std::clamp(request.pitch, kMinPitch, kMaxPitch);
  if (rate != request.rateWpm) {
    u.warnings.push_back("rate " + std::to_string(request.rateWpm) + " wpm clamped to " +
                         std::to_string(rate));
  }
  if (pitch != request.pitch) {
    u.warnings.push_back("pitch " + std::to_string(request.pitch) + " clamped to " +
                         std::to_string(pitch));
  }
  std::string key = u.voice + '\n' + std::to_string(rate) + '\n' + std::to_string(pitch) + '\n';
  for (const bml::SpeechToken& t : request.tokens) {
    key += t.kind == bml::SpeechToken::Kind::Sync ? "\x01" : "\x02";
    key += t.text;
  }
  for (auto it = lib.cache.begin(); it != lib.cache.end(); ++it) {
    if (it->key != key) continue;
    lib.cache.splice(lib.cache.begin(), lib.cache, it);
    SpeechUtterance hit = it->utterance;
    hit.warnings = std::move(u.warnings);
    if (on_chunk) {
      SpeechUtterance shape;
      shape.samples = hit.samples;
      shape.sampleRate = hit.sampleRate;
      for (const PcmChunk& c : split_pcm(shape, kSynthBufferMs / 1000.0)) on_chunk(c);
    }
    return hit;
  }
  espeak_SetParameter(espeakRATE, rate, 0);
  espeak_SetParameter(espeakPITCH, pitch, 0);
  SynthRun run;
  run.sampleRate = u.sampleRate;
  run.onChunk = &on_chunk;
  run.maxSamples = static_cast<std::size_t>(kMaxUtteranceSeconds * u.sampleRate);
  lib.run = &run;
  const espeak_ERROR err =
      espeak_Synth(ssml.text.c_str(), ssml.text.size() + 1, 0, POS_CHARACTER, 0,
                   espeakSSML | espeakCHARS_UTF8, nullptr, nullptr);
  lib.run = nullptr;
  if (err != EE_OK) {
    u.warnings.push_back("espeak-ng synthesis failed (error " + std::to_string(err) + ")");
    run = SynthRun{};
  }
  if (run.cut) {
    u.warnings.push_back("speech longer than " +
                         std::to_string(static_cast<int>(kMaxUtteranceSeconds)) +
                         " s of audio (kMaxUtteranceSeconds): the rest is not spoken");
  }
  u.samples = std::move(run.samples);
  u.duration = u.sampleRate > 0 ? static_cast<double>(u.samples.size()) / u.sampleRate : 0.0;
  interpret(ssml, request, run.events, u);
  const std::size_t bytes = u.samples.size() * sizeof(std::int16_t);
  if (err == EE_OK && bytes <= kUtteranceCacheBytes) {
    CacheEntry entry{std::move(key), u};
    entry.utterance.warnings.clear();
    lib.cache.push_front(std::move(entry));
    lib.cacheBytes += bytes;
    while (lib.cache.size() > kUtteranceCacheSize || lib.cacheBytes > kUtteranceCacheBytes) {
      lib.cacheBytes -= lib.cache.back().utterance.samples.size() * sizeof(std::int16_t);
      lib.cache.pop_back();
    }
  }
  return u;
}

void SpeechSynthesizer::clear_cache() {
  Library& lib = library();
  std::lock_guard<std::mutex> lock(lib.mutex);
  lib.cache.clear();
  lib.cacheBytes = 0;
}

}  // namespace vagus::speech
