// to_xml: standard BML 1.0 feedback, one line, escaped, in the bml namespace.
#include <pugixml.hpp>

#include "helpers.h"

namespace vagus {
namespace {

pugi::xml_node parse(pugi::xml_document& doc, const std::string& xml) {
  const auto ok = doc.load_string(xml.c_str());
  EXPECT_TRUE(ok) << xml;
  return doc.first_child();
}

TEST(Xml, BlockProgress) {
  const std::string x = to_xml(BlockProgress{"bml1:start", 1.25, "ict"});
  EXPECT_EQ(x, "<blockProgress xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"bml1:start\" "
               "globalTime=\"1.250000\" characterId=\"ict\"/>");
}

TEST(Xml, SyncPointProgress) {
  pugi::xml_document doc;
  auto n = parse(doc, to_xml(SyncPointProgress{"bml1:f:stroke", 0.5, 2.0000004, "ict"}));
  EXPECT_STREQ(n.name(), "syncPointProgress");
  EXPECT_STREQ(n.attribute("id").value(), "bml1:f:stroke");
  EXPECT_STREQ(n.attribute("time").value(), "0.500000");
  EXPECT_STREQ(n.attribute("globalTime").value(), "2.000000");
}

TEST(Xml, WarningIsEscapedAndOnOneLine) {
  const std::string x = to_xml(bml::Warning{"b<1>:f", bml::WarningType::NoSuchTarget,
                                            "target \"a&b\"\nnot <known>"});
  EXPECT_EQ(x.find('\n'), std::string::npos);
  pugi::xml_document doc;
  auto n = parse(doc, x);
  EXPECT_STREQ(n.name(), "warningFeedback");
  EXPECT_STREQ(n.attribute("type").value(), "NO_SUCH_TARGET");
  EXPECT_STREQ(n.attribute("id").value(), "b<1>:f");
  EXPECT_STREQ(n.child_value(), "target \"a&b\"\nnot <known>");
  EXPECT_STREQ(n.attribute("xmlns").value(), bml::kCoreNamespace);
}

TEST(Xml, PredictionFeedback) {
  PredictionFeedback p{"bml1", 1.0, 3.0, "ict",
                       {{"f", "faceLexeme", {{"start", 1.0}, {"attackPeak", 1.1}, {"relax", 1.9}, {"end", 2.0}}},
                        {"s", "speech", {{"start", 1.0}, {"tm1", 1.5}, {"end", 3.0}}},
                        {"h", "head", {{"start", 1.0}, {"stroke", 1.4}, {"stroke:2", 1.8}, {"end", 2.1}}},
                        {"a", "ans", {{"start", 1.0}, {"end", 3.0}}}}};
  const std::string x = to_xml(p);
  EXPECT_EQ(x.find('\n'), std::string::npos);
  pugi::xml_document doc;
  auto n = parse(doc, x);
  EXPECT_STREQ(n.name(), "predictionFeedback");
  EXPECT_STREQ(n.child("bml").attribute("id").value(), "bml1");
  EXPECT_STREQ(n.child("bml").attribute("globalEnd").value(), "3.000000");
  EXPECT_STREQ(n.child("faceLexeme").attribute("attackPeak").value(), "1.100000");
  EXPECT_STREQ(n.child("speech").child("sync").attribute("id").value(), "tm1");
  EXPECT_STREQ(n.child("head").child("sync").attribute("id").value(), "stroke:2");
  EXPECT_STREQ(n.child("vg:ans").attribute("end").value(), "3.000000");
  EXPECT_STREQ(n.attribute("xmlns:vg").value(), bml::kVagusNamespace);
}

TEST(Xml, EveryFeedbackOfARunParses) {
  Realizer r;
  r.perform(test::block_xml(R"(<speech id="s"><text>a <sync id="m"/> b</text></speech>
                               <gaze id="g" target="nowhere"/><vg:emotion id="e" name="anger"/>)"),
            7, 0.0);
  r.step(5.0);
  int n = 0;
  for (const auto& e : r.take_feedback()) {
    pugi::xml_document doc;
    const std::string x = to_xml(e.feedback);
    EXPECT_TRUE(doc.load_string(x.c_str())) << x;
    EXPECT_EQ(x.find('\n'), std::string::npos);
    EXPECT_EQ(e.client, 7u);
    ++n;
  }
  EXPECT_GT(n, 8);
}

}  // namespace
}  // namespace vagus
