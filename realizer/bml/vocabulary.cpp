// The tables behind vocabulary.h. Ranges come from the BML 1.0 standard (amounts 0..1), the
// seed paper (tones 0..100, effectors 0..1) and the Vagus extension contract; the few limits
// of our own (repetitions, tear frequency, luminance, playback speed) are named here and
// listed in bml_schema/README.md.
#include "vocabulary.h"

#include "vagus/face_state.h"
#include "vagus/limits.h"

namespace vagus::bml::vocabulary {

namespace {

using V = ValueKind;
using SV = std::string_view;

// Limits of our own choosing: beyond them a value means nothing a face can show.
constexpr double kMaxRepetition = 20;        // head nods/shakes in one behaviour
constexpr double kMaxTearFrequency = 10.0;   // tears per second
constexpr double kMaxLuminance = 1.0e5;      // cd/m2, about direct sunlight on snow
constexpr double kMaxAnimationRepeat = 1000;  // clip repetitions in one vg:animation

// Sync points, in temporal order.
constexpr SV kStartEnd[] = {"start", "end"};
constexpr SV kFaceSyncs[] = {"start", "attackPeak", "relax", "end"};
constexpr SV kGazeSyncs[] = {"start", "ready", "relax", "end"};
constexpr SV kStrokeSyncs[] = {"start", "ready", "strokeStart", "stroke", "strokeEnd", "relax",
                               "end"};
constexpr SV kAllSyncs[] = {"start", "ready", "attackPeak", "strokeStart", "stroke",
                            "strokeEnd", "relax", "end"};

// Enumerations.
constexpr SV kSides[] = {"LEFT", "RIGHT", "BOTH"};
constexpr SV kInfluences[] = {"EYES", "NECK", "HEAD", "SHOULDER", "WAIST", "WHOLE"};
constexpr SV kOffsetDirections[] = {"RIGHT", "LEFT", "UP", "DOWN",
                                    "UPRIGHT", "UPLEFT", "DOWNLEFT", "DOWNRIGHT"};
constexpr SV kHandModes[] = {"LEFT_HAND", "RIGHT_HAND", "BOTH_HANDS"};
constexpr SV kStances[] = {"STANDING", "SITTING", "CROUCHING", "LYING"};
constexpr SV kEffectors[] = {"skinTone", "pupil", "scleraRedness", "sweat", "tearLine"};
constexpr SV kAnsCoupling[] = {"consistent", "inconsistent", "none"};
// vg:effectorShift value="release": hand the effector back to the tones (the synergy model).
constexpr SV kEffectorShiftWords[] = {"release"};

constexpr AttributeSpec amount() { return {"amount", V::Number, false, 0.0, 1.0}; }

// Attributes per behaviour (besides id and the sync points).
constexpr AttributeSpec kFaceLexemeAttrs[] = {{"lexeme", V::Lexeme, true}, amount()};
constexpr AttributeSpec kFaceFacsAttrs[] = {
    {"au", V::Integer, true, 1, kMaxActionUnit, /*clamp=*/false},
    {"side", V::Enum, false, 0, 0, true, kSides},
    amount()};
constexpr AttributeSpec kGazeAttrs[] = {
    {"target", V::Text, true},
    {"influence", V::Enum, false, 0, 0, true, kInfluences},
    {"offsetAngle", V::Number, false, -180.0, 180.0},
    {"offsetDirection", V::Enum, false, 0, 0, true, kOffsetDirections},
    // Oculomotor settings (urn:vagus:bml:1.0 attributes on the core element): they hold while
    // the gaze runs (gaze) or from then on (gazeShift); see docs/TIMING.md.
    {"vg:blinkRate", V::Number, false, 0.0, kMaxBlinkRatePerMinute},
    {"vg:fixation", V::Number, false, 0.0, 1.0},
    {"vg:eyeSpeed", V::Number, false, 0.25, 4.0}};
constexpr AttributeSpec kHeadAttrs[] = {{"lexeme", V::Lexeme, true},
                                        {"repetition", V::Integer, false, 1, kMaxRepetition},
                                        amount()};
// headDirectionShift turns towards a target, or by angles in degrees (a Vagus addition for
// clients without named targets: yaw left+, pitch up+, roll).
constexpr AttributeSpec kHeadDirectionAttrs[] = {{"target", V::Text, false},
                                                 {"yaw", V::Number, false, -180.0, 180.0},
                                                 {"pitch", V::Number, false, -180.0, 180.0},
                                                 {"roll", V::Number, false, -180.0, 180.0}};
constexpr SV kHeadDirectionOneOf[] = {"target", "yaw", "pitch", "roll"};
constexpr AttributeSpec kGestureAttrs[] = {{"lexeme", V::Lexeme, true},
                                           {"mode", V::Enum, false, 0, 0, true, kHandModes}};
constexpr AttributeSpec kPointingAttrs[] = {{"target", V::Text, true},
                                            {"mode", V::Enum, false, 0, 0, true, kHandModes}};
constexpr AttributeSpec kLocomotionAttrs[] = {{"target", V::Text, true},
                                              {"manner", V::Lexeme, false}};

constexpr AttributeSpec kAnsAttrs[] = {{"sympathetic", V::Number, false, 0.0, 100.0},
                                       {"parasympathetic", V::Number, false, 0.0, 100.0}};
constexpr SV kAnsOneOf[] = {"sympathetic", "parasympathetic"};
constexpr AttributeSpec kEffectorAttrs[] = {{"name", V::Enum, true, 0, 0, true, kEffectors},
                                            {"value", V::Number, true, 0.0, 1.0}};
constexpr AttributeSpec kEffectorShiftAttrs[] = {
    {"name", V::Enum, true, 0, 0, true, kEffectors},
    {"value", V::Number, true, 0.0, 1.0, true, {}, kEffectorShiftWords}};
constexpr AttributeSpec kTearsAttrs[] = {{"frequency", V::Number, false, 0.0, kMaxTearFrequency},
                                         {"side", V::Enum, false, 0, 0, true, kSides}};
// A tears shift needs the frequency it moves to (0 stops the tears).
constexpr AttributeSpec kTearsShiftAttrs[] = {
    {"frequency", V::Number, true, 0.0, kMaxTearFrequency},
    {"side", V::Enum, false, 0, 0, true, kSides}};
// Any bundle name: which bundles exist is the ExpressionLibrary's business (user bundles).
constexpr AttributeSpec kEmotionAttrs[] = {{"name", V::Text, true},
                                           amount(),
                                           {"ans", V::Enum, false, 0, 0, true, kAnsCoupling}};
constexpr AttributeSpec kLightAttrs[] = {{"luminance", V::Number, true, 0.0, kMaxLuminance}};
constexpr AttributeSpec kAppraisalAttrs[] = {
    {"novelty", V::Number, false, -1.0, 1.0},
    {"pleasantness", V::Number, false, -1.0, 1.0},
    {"goalConduciveness", V::Number, false, -1.0, 1.0},
    {"copingPotential", V::Number, false, -1.0, 1.0},
    {"normCompatibility", V::Number, false, -1.0, 1.0},
    {"control", V::Number, false, -1.0, 1.0},
    {"power", V::Number, false, -1.0, 1.0},
    amount(),
    {"ans", V::Enum, false, 0, 0, true, kAnsCoupling}};
constexpr SV kAppraisalOneOf[] = {"novelty", "pleasantness", "goalConduciveness",
                                  "copingPotential", "normCompatibility", "control", "power"};
constexpr AttributeSpec kAnimationAttrs[] = {
    {"name", V::Text, true},
    {"speed", V::Number, false, kMinAnimationSpeed, kMaxAnimationSpeed},
    amount(),
    {"repeat", V::Integer, false, 1, kMaxAnimationRepeat}};
// speech: the espeak-ng voice (name or language; unknown: the language, then en, with a
// warning from the synthesiser) and the speaking rate in words per minute, espeak-ng's range.
constexpr AttributeSpec kSpeechAttrs[] = {{"vg:voice", V::Text, false},
                                          {"vg:rate", V::Number, false, 80.0, 450.0}};
constexpr AttributeSpec kTargetAttrs[] = {{"name", V::Text, false},
                                          {"position", V::Vector3, true}};

using T = BehaviourType;
using N = Namespace;

// In BehaviourType order, so that spec_of() can index.
const BehaviourSpec kBehaviours[] = {
    {T::Face, "face", N::Core, kFaceSyncs, kFaceLexemeAttrs},
    {T::FaceLexeme, "faceLexeme", N::Core, kFaceSyncs, kFaceLexemeAttrs},
    {T::FaceShift, "faceShift", N::Core, kStartEnd, kFaceLexemeAttrs},
    {T::FaceFacs, "faceFacs", N::CoreExtensions, kFaceSyncs, kFaceFacsAttrs},
    {T::Gaze, "gaze", N::Core, kGazeSyncs, kGazeAttrs},
    {T::GazeShift, "gazeShift", N::Core, kStartEnd, kGazeAttrs},
    {T::Head, "head", N::Core, kStrokeSyncs, kHeadAttrs},
    {T::HeadDirectionShift, "headDirectionShift", N::Core, kStartEnd, kHeadDirectionAttrs,
     kHeadDirectionOneOf},
    {T::Posture, "posture", N::Core, kGazeSyncs, {}},
    {T::PostureShift, "postureShift", N::Core, kStartEnd, {}},
    {T::Gesture, "gesture", N::Core, kStrokeSyncs, kGestureAttrs},
    {T::Pointing, "pointing", N::Core, kStrokeSyncs, kPointingAttrs},
    {T::Speech, "speech", N::Core, kStartEnd, kSpeechAttrs},
    {T::Wait, "wait", N::Core, kStartEnd, {}},
    {T::Locomotion, "locomotion", N::Core, kStartEnd, kLocomotionAttrs},
    {T::Ans, "ans", N::Vagus, kFaceSyncs, kAnsAttrs, kAnsOneOf},
    {T::AnsShift, "ansShift", N::Vagus, kStartEnd, kAnsAttrs, kAnsOneOf},
    {T::Effector, "effector", N::Vagus, kFaceSyncs, kEffectorAttrs},
    {T::EffectorShift, "effectorShift", N::Vagus, kStartEnd, kEffectorShiftAttrs},
    {T::Tears, "tears", N::Vagus, kFaceSyncs, kTearsAttrs},
    {T::Emotion, "emotion", N::Vagus, kFaceSyncs, kEmotionAttrs},
    {T::Light, "light", N::Vagus, kFaceSyncs, kLightAttrs},
    {T::Appraisal, "appraisal", N::Vagus, kFaceSyncs, kAppraisalAttrs, kAppraisalOneOf},
    {T::Animation, "animation", N::Vagus, kFaceSyncs, kAnimationAttrs},
    {T::Target, "target", N::Vagus, kStartEnd, kTargetAttrs},
    // Persistent light and tears: the value moves over start..end and then stays, so a
    // client can hold them without a REPLACE (which would end every other client's blocks).
    {T::LightShift, "lightShift", N::Vagus, kStartEnd, kLightAttrs},
    {T::TearsShift, "tearsShift", N::Vagus, kStartEnd, kTearsShiftAttrs},
};

static_assert(sizeof(kBehaviours) / sizeof(kBehaviours[0]) ==
              static_cast<std::size_t>(BehaviourType::TearsShift) + 1);

// Further elements that parse into an existing behaviour type (spec_of() gives the type's own
// element above). vg:faceFacsShift is faceShift by Action Unit number: BML 1.0's faceShift
// takes a lexeme only, so without it an AU could not be held at a new, possibly lower, value
// without a REPLACE. Same attributes as faceFacs, start and end like every shift.
const BehaviourSpec kOtherForms[] = {
    {T::FaceShift, "faceFacsShift", N::Vagus, kStartEnd, kFaceFacsAttrs},
};

}  // namespace

const BehaviourSpec* find_behaviour(Namespace ns, std::string_view element) {
  for (const BehaviourSpec& spec : kBehaviours) {
    if (spec.element != element) continue;
    if (spec.ns == ns) return &spec;
    // faceFacs is a core extension, but many clients write it in the core namespace.
    if (spec.type == BehaviourType::FaceFacs && ns == Namespace::Core) return &spec;
  }
  for (const BehaviourSpec& spec : kOtherForms) {
    if (spec.element == element && spec.ns == ns) return &spec;
  }
  return nullptr;
}

const BehaviourSpec& spec_of(BehaviourType type) {
  return kBehaviours[static_cast<std::size_t>(type)];
}

std::span<const BehaviourSpec> all_behaviours() { return kBehaviours; }

const AttributeSpec* find_attribute(const BehaviourSpec& spec, std::string_view name) {
  for (const AttributeSpec& attribute : spec.attributes) {
    if (attribute.name == name) return &attribute;
  }
  return nullptr;
}

bool has_sync(const BehaviourSpec& spec, std::string_view sync) {
  for (std::string_view s : spec.syncs) {
    if (s == sync) return true;
  }
  return false;
}

bool is_standard_sync(std::string_view name) {
  for (std::string_view s : kAllSyncs) {
    if (s == name) return true;
  }
  return false;
}

std::span<const std::string_view> stance_types() { return kStances; }

}  // namespace vagus::bml::vocabulary
