#pragma once
// The product's Mamdani engine rebuilt in fuzzylite 6, the independent oracle shared by the
// fuzzy tests and the fuzzy benchmark (fuzzylite is never linked into the product).
#include <fl/Headers.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <uvms/control/fuzzy.hpp>

namespace uvms::fuzzy::oracle {

/// The same engine in fuzzylite: min conjunction, min implication, max aggregation,
/// centroid sampled at `resolution` midpoints.
inline std::unique_ptr<fl::Engine> buildFuzzylite(const EngineConfig& c, int resolution) {
  auto engine = std::make_unique<fl::Engine>("oracle");
  auto addInput = [&](const char* name, const TermSet& terms) {
    auto* v = new fl::InputVariable(name, -1.0, 1.0);
    v->setLockValueInRange(true);
    for (int k = 0; k < kTerms; ++k) {
      v->addTerm(new fl::Triangle(kTermNames[k], terms[k].a, terms[k].b, terms[k].c));
    }
    engine->addInputVariable(v);
  };
  addInput("e", c.e_terms);
  addInput("edot", c.edot_terms);
  auto* rho = new fl::OutputVariable("rho", c.output_min, c.output_max);
  for (int k = 0; k < kTerms; ++k) {
    const Triangle& t = c.output_terms[k];
    rho->addTerm(new fl::Triangle(kTermNames[k], t.a, t.b, t.c));
  }
  rho->setDefuzzifier(new fl::Centroid(resolution));
  rho->setAggregation(new fl::Maximum);
  rho->setDefaultValue(0.0);
  engine->addOutputVariable(rho);
  auto* rules = new fl::RuleBlock("rules");
  rules->setConjunction(new fl::Minimum);
  rules->setImplication(new fl::Minimum);
  rules->setActivation(new fl::General);
  for (int i = 0; i < kTerms; ++i) {
    for (int j = 0; j < kTerms; ++j) {
      const std::string text = std::string("if e is ") + kTermNames[j] + " and edot is " +
                               kTermNames[i] + " then rho is " + kTermNames[c.rules[i][j]];
      rules->addRule(fl::Rule::parse(text, engine.get()));
    }
  }
  engine->addRuleBlock(rules);
  std::string status;
  if (!engine->isReady(&status)) throw std::runtime_error("fuzzylite engine: " + status);
  return engine;
}

}  // namespace uvms::fuzzy::oracle
