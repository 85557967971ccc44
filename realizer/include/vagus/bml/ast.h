// The parsed form of one BML block. Pure data: parse_block() builds it, the scheduler reads it.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/bml/warning.h"

namespace vagus::bml {

inline constexpr const char* kCoreNamespace = "http://www.bml-initiative.org/bml/bml-1.0";
inline constexpr const char* kCoreExtensionsNamespace =
    "http://www.bml-initiative.org/bml/coreextensions-1.0";
inline constexpr const char* kVagusNamespace = "urn:vagus:bml:1.0";

enum class Composition { Merge, Append, Replace };

enum class BehaviourType {
  // BML 1.0 core (faceFacs from the core extensions)
  Face, FaceLexeme, FaceShift, FaceFacs,
  Gaze, GazeShift, Head, HeadDirectionShift,
  Posture, PostureShift, Gesture, Pointing,
  Speech, Wait, Locomotion,
  // Vagus extension (urn:vagus:bml:1.0)
  Ans, AnsShift, Effector, EffectorShift, Tears, Emotion, Light, Appraisal, Animation,
  Target,  // vg:target: registers a named gaze target in character space
  // Persistent forms of vg:light and vg:tears (after Target: the order above is kept).
  LightShift, TearsShift,
};
// The last BehaviourType, for code and tests that visit every type: move it with the enum.
inline constexpr BehaviourType kLastBehaviourType = BehaviourType::TearsShift;

// Element name as written in BML ("faceLexeme", "ansShift", ...), without prefix.
const char* behaviour_type_name(BehaviourType type);

// A reference to a sync point: [block:]behaviour:sync[:N][+|-offset].
struct SyncRef {
  std::string block;      // empty: the block that contains the reference
  std::string behaviour;
  std::string sync;       // "start", "stroke", a speech <sync id>, ...
  int index = 0;          // N of "stroke:N" (1-based); 0 when not given
  double offset = 0.0;    // seconds, may be negative
};

// The value of a time attribute or a constraint member: a number or a reference.
struct TimeValue {
  std::optional<double> seconds;  // absolute, relative to the block's start
  std::optional<SyncRef> ref;
};

// One timing attribute of a behaviour, e.g. stroke="beh1:end+0.5".
struct SyncSpec {
  std::string sync;  // sync point name
  TimeValue value;
};

// A token of a speech text: a word, or a <sync id> marker between words.
struct SpeechToken {
  enum class Kind { Word, Sync } kind = Kind::Word;
  std::string text;  // the word, or the sync id
};

struct Behaviour {
  std::string id;
  BehaviourType type = BehaviourType::Wait;
  std::vector<SyncSpec> timing;                  // the time attributes given, in document order
  std::map<std::string, std::string> attributes; // every other attribute in the behaviour's
                                                 // own or no namespace, by local name
  std::vector<SpeechToken> speech;               // speech only: <text> with its <sync> markers
  bool required = false;                         // inside <required>
  int line = 0;                                  // source position, for messages
  std::string element;                           // local name as read ("faceFacsShift" for a
                                                 // faceShift by AU); empty when built in code
};

struct Constraint {
  enum class Kind { Synchronize, Before, After } kind = Kind::Synchronize;
  std::string id;
  // before/after: `anchor` is the ref attribute of <before>/<after>; every member must come
  // before/after it. synchronize: all members (and the anchor, if given) coincide.
  std::optional<TimeValue> anchor;
  std::vector<TimeValue> members;
  bool required = false;
};

struct Block {
  std::string id;
  std::string characterId;
  Composition composition = Composition::Merge;
  std::vector<Behaviour> behaviours;
  std::vector<Constraint> constraints;
};

struct ParseResult {
  std::optional<Block> block;     // absent when the document cannot be performed at all
  std::vector<Warning> warnings;  // everything skipped or doubtful, in document order
};

// Limits of parse_block(), listed with the accepted vocabulary in bml_schema/README.md. The
// parser runs on the daemon's clock thread, so each bounds the work one document can cause;
// a document over a limit is refused (PARSING_FAILURE, no block) as soon as it is found.
inline constexpr std::size_t kMaxDocumentBytes = 4u << 20;  // longer: PARSING_FAILURE, no block
inline constexpr std::size_t kMaxParsedBehaviours = 4096;   // more: PARSING_FAILURE, no block
inline constexpr std::size_t kMaxWarnings = 100;            // beyond: one summary warning
// Attributes (namespace declarations included) on any one element. The richest BML element
// needs a few dozen (a speech timed at its sync markers, a <bml> declaring namespaces); tens of
// thousands are an attack on the parser. More: PARSING_FAILURE, no block.
inline constexpr std::size_t kMaxAttributesPerElement = 256;
// Bytes of the words of all speeches of a block. Synthesis costs time and memory in proportion
// to the text; 16 KiB is about 2,700 words, some 18 minutes of speech, far more than a turn of
// dialogue. More: PARSING_FAILURE, no block.
inline constexpr std::size_t kMaxSpeechBytesPerBlock = 16u << 10;
// Sync points named by all <constraint>s of a block (group refs and <sync ref> members). The
// scheduler checks every constraint each time it places a behaviour; this keeps that work
// proportional to the block's behaviours. More: PARSING_FAILURE, no block.
inline constexpr std::size_t kMaxConstraintPoints = 4096;

// Parses one BML document. Never throws on bad input: problems become warnings.
ParseResult parse_block(std::string_view xml);

// Parses a sync reference or a number ("1.5", "beh1:stroke:2-0.3", "bml2:g1:end").
// Returns nullopt and fills `error` when the text is not a valid time value.
std::optional<TimeValue> parse_time_value(std::string_view text, std::string* error = nullptr);

}  // namespace vagus::bml
