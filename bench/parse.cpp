// Speed of the BML parser: a typical 10-behaviour block with cross references (the size of
// one conversational turn), the sync-reference grammar alone, a large block, and hostile
// documents of the size that once stalled the clock thread (tens of thousands of attributes).
//
//   bench_parse --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <string>

#include "../tests/support/hostile_bml.h"
#include "vagus/bml/ast.h"

namespace {

// Ten behaviours, each timed against another one, plus a constraint.
const std::string kTenBehaviours = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0"
     xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0"
     xmlns:vg="urn:vagus:bml:1.0" id="bml1" characterId="vagus" composition="MERGE">
  <vg:target id="listener" position="0 0 0.8"/>
  <gaze id="g1" target="listener" influence="HEAD" start="0" ready="0.3"/>
  <speech id="s1" start="g1:ready+0.1">
    <text>Well, <sync id="w1"/>I did not expect <sync id="w2"/>that at all.</text>
  </speech>
  <head id="h1" lexeme="NOD" repetition="2" stroke="s1:w1" end="s1:w2"/>
  <ext:faceFacs id="au1" au="1" amount="0.6" start="s1:w1" attackPeak="h1:stroke:2"
                end="s1:end+0.5"/>
  <ext:faceFacs id="au2" au="2" amount="0.6" start="au1:start" end="au1:end"/>
  <faceLexeme id="f1" lexeme="WIDEN_EYES" amount="0.4" start="s1:w2-0.2" end="s1:end"/>
  <vg:ans id="a1" sympathetic="70" parasympathetic="20" start="s1:w2" end="s1:end+3"/>
  <vg:emotion id="e1" name="surprise" amount="0.7" ans="consistent" start="s1:w2"/>
  <gesture id="ge1" lexeme="BEAT" mode="RIGHT_HAND" stroke="s1:w2"/>
  <constraint id="c1">
    <synchronize ref="e1:attackPeak"><sync ref="au1:attackPeak"/></synchronize>
  </constraint>
</bml>)";

void BM_ParseTenBehaviourBlock(benchmark::State& state) {
  std::size_t behaviours = 0;
  for (auto _ : state) {
    vagus::bml::ParseResult result = vagus::bml::parse_block(kTenBehaviours);
    behaviours = result.block ? result.block->behaviours.size() : 0;
    benchmark::DoNotOptimize(result);
  }
  if (behaviours != 10) state.SkipWithError("the benchmark block did not parse cleanly");
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * kTenBehaviours.size()));
  state.counters["behaviours/s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * behaviours), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ParseTenBehaviourBlock);

void BM_ParseTimeValue(benchmark::State& state) {
  const char* const refs[] = {"1.25", "s1:w2-0.2", "bml2:h1:stroke:2 + 0.5", "g1:ready"};
  std::size_t i = 0;
  for (auto _ : state) {
    auto value = vagus::bml::parse_time_value(refs[i++ & 3]);
    benchmark::DoNotOptimize(value);
  }
}
BENCHMARK(BM_ParseTimeValue);

// A block of N faceFacs chained one after the other.
void BM_ParseChainedBlock(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::string xml = "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"big\">";
  for (int i = 0; i < n; ++i) {
    xml += "<faceFacs id=\"f" + std::to_string(i) + "\" au=\"" + std::to_string(1 + i % 40) +
           "\" amount=\"0.5\" start=\"" +
           (i == 0 ? std::string("0") : "f" + std::to_string(i - 1) + ":end-0.1") + "\"/>";
  }
  xml += "</bml>";
  for (auto _ : state) {
    vagus::bml::ParseResult result = vagus::bml::parse_block(xml);
    benchmark::DoNotOptimize(result);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * xml.size()));
  state.counters["behaviours/s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * n, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ParseChainedBlock)->Arg(100)->Arg(1000);

void BM_ParseHostileAttributes(benchmark::State& state) {
  // N attributes on one element (refused by kMaxAttributesPerElement) or spread over N/20.
  const std::string xml =
      vagus::test::many_attributes(static_cast<int>(state.range(0)), state.range(1) != 0);
  for (auto _ : state) {
    vagus::bml::ParseResult result = vagus::bml::parse_block(xml);
    benchmark::DoNotOptimize(result);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * xml.size()));
  state.counters["attributes/s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(state.range(0)),
      benchmark::Counter::kIsRate);
}
// Args: attributes, spread over elements (0: all on one element).
BENCHMARK(BM_ParseHostileAttributes)
    ->Args({10000, 0})->Args({80000, 0})->Args({10000, 1})->Args({80000, 1})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
