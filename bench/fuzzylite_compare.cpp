// fuzzylite_compare.cpp - the RLS block's Mamdani box (blocks/fuzzy.c, exact centroid) against
// fuzzylite 6 (Debian libfuzzylite-dev) on the same FIS: seed 000's box with eta_min = 1.25,
// eta_max = 10. fuzzylite samples the centroid on `resolution` points; the exact centroid must
// agree within that sampling error, which shrinks as the resolution grows. Prints, in the
// format of bench.c: the largest difference at each resolution, and ns per inference of both.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fl/Headers.h>

extern "C" {
#include "../blocks/fuzzy.h"
}

static fdi_fis ours() {
  fdi_fis f;
  fdi_fis_forgetting_box(&f, 1.25, 10.0, nullptr, nullptr);
  return f;
}

static fl::Engine *theirs(int resolution, fl::InputVariable **de, fl::InputVariable **lam,
                          fl::OutputVariable **out) {
  using namespace fl;
  Engine *e = new Engine("fff");
  *de = new InputVariable("de", -30.0, 30.0);
  (*de)->addTerm(new Ramp("Negative", -1.25, -10.0));
  (*de)->addTerm(new Trapezoid("Null", -10.0, -1.25, 1.25, 10.0));
  (*de)->addTerm(new Ramp("Positive", 1.25, 10.0));
  *lam = new InputVariable("lambda", 0.8, 1.0);
  (*lam)->addTerm(new Ramp("Small", 0.9, 0.85));
  (*lam)->addTerm(new Triangle("Mean", 0.85, 0.9, 0.95));
  (*lam)->addTerm(new Ramp("Great", 0.9, 0.95));
  *out = new OutputVariable("next", 0.8, 1.0);
  (*out)->addTerm(new Ramp("Small", 0.9, 0.85));
  (*out)->addTerm(new Triangle("Mean", 0.85, 0.9, 0.95));
  (*out)->addTerm(new Ramp("Great", 0.9, 0.95));
  (*out)->setAggregation(new Maximum);
  (*out)->setDefuzzifier(new Centroid(resolution));
  e->addInputVariable(*de);
  e->addInputVariable(*lam);
  e->addOutputVariable(*out);
  RuleBlock *rb = new RuleBlock;
  rb->setConjunction(new Minimum);
  rb->setImplication(new Minimum);
  rb->setActivation(new General);
  const char *rows[3] = {"Negative", "Null", "Positive"}, *cols[3] = {"Small", "Mean", "Great"};
  const char *table[3][3] = {
      {"Small", "Mean", "Great"}, {"Mean", "Great", "Great"}, {"Small", "Small", "Mean"}};
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      char rule[160];
      std::snprintf(rule, sizeof rule, "if de is %s and lambda is %s then next is %s", rows[i],
                    cols[j], table[i][j]);
      rb->addRule(Rule::parse(rule, e));
    }
  e->addRuleBlock(rb);
  return e;
}

// ns per inference of one timed pass of fuzzylite at one resolution over the N inputs; the
// largest difference from `exact` goes into *worst.
static double their_pass(fl::Engine *e, fl::InputVariable *de, fl::InputVariable *lam,
                         fl::OutputVariable *out, const double *x1, const double *x2,
                         const double *exact, int n, double *worst) {
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; i++) {
    de->setValue(x1[i]);
    lam->setValue(x2[i]);
    e->process();
    *worst = std::fmax(*worst, std::fabs(out->getValue() - exact[i]));
  }
  return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() /
         (double)n;
}

int main() {
  const int N = 2000, ROUNDS = 15;
  fdi_fis f = ours();
  double x1[N], x2[N], exact[N];
  unsigned long s = 2024;
  for (int i = 0; i < N; i++) {
    s = s * 6364136223846793005ul + 1442695040888963407ul;
    x1[i] = ((double)(s >> 11) / 9007199254740992.0 - 0.5) * 30.0;
    s = s * 6364136223846793005ul + 1442695040888963407ul;
    x2[i] = 0.8 + 0.2 * (double)(s >> 11) / 9007199254740992.0;
  }
  const int resolutions[] = {100, 1000, 10000};
  fl::InputVariable *de[3], *lam[3];
  fl::OutputVariable *out[3];
  fl::Engine *e[3];
  double ns[3] = {1e300, 1e300, 1e300}, worst[3] = {0.0, 0.0, 0.0}, ns_ours = 1e300;
  for (int k = 0; k < 3; k++) e[k] = theirs(resolutions[k], &de[k], &lam[k], &out[k]);
  /* Each figure is the best of several timed passes over the same 2000 inputs, the passes of
   * both libraries taken in turn (this machine is shared and its speed drifts: the best pass is
   * the one least disturbed, and the two libraries see the same moments). Resolution 10 000
   * takes 0.4 s a pass: two passes. */
  for (int round = 0; round < ROUNDS; round++) {
    auto t0 = std::chrono::steady_clock::now();
    for (int rep = 0; rep < 20; rep++)
      for (int i = 0; i < N; i++) exact[i] = fdi_fis_centroid(&f, x1[i], x2[i]);
    ns_ours = std::fmin(
        ns_ours,
        std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() /
            (20.0 * N));
    for (int k = 0; k < 3; k++)
      if (resolutions[k] < 10000 || round >= ROUNDS - 2)
        ns[k] =
            std::fmin(ns[k], their_pass(e[k], de[k], lam[k], out[k], x1, x2, exact, N, &worst[k]));
  }
  std::printf("bench %-24s %8.1f ns/inference\n", "fuzzy.exact_centroid", ns_ours);
  for (int k = 0; k < 3; k++) {
    char name[64];
    std::snprintf(name, sizeof name, "fuzzylite.centroid(%d)", resolutions[k]);
    std::printf(
        "bench %-24s %8.1f ns/inference (%.0fx ours); max |difference| %.2e, sampling step %.1e\n",
        name, ns[k], ns[k] / ns_ours, worst[k], 0.2 / resolutions[k]);
    delete e[k];
  }
  return 0;
}
