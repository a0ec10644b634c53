// test_cpp_host.cpp - a C++ host of the library: every public header compiles as C++ (each
// declares its functions extern "C"), and a C++ program links libfdi and libfdi-sim, loads a
// config with a plant, runs it and reads a result that has a closed form. Exit status 0 or 1.
#include <cmath>
#include <cstdio>

#include <fdi/alarm_watch.h>
#include <fdi/alarms.h>
#include <fdi/block.h>
#include <fdi/csv.h>
#include <fdi/fdi.h>
#include <fdi/frm.h>
#include <fdi/live.h>
#include <fdi/plant.h>
#include <fdi/plugin.h>
#include <fdi/rng.h>
#include <fdi/sim.h>

// One function of each header, by address: a header without extern "C" would leave a mangled
// name here that the C libraries do not define, and the link would fail.
static void (*const declared[])() = {reinterpret_cast<void (*)()>(&fdi_alarm_watch_new),
                                     reinterpret_cast<void (*)()>(&fdi_alarm_count),
                                     reinterpret_cast<void (*)()>(&fdi_shortest),
                                     reinterpret_cast<void (*)()>(&fdi_engine_load),
                                     reinterpret_cast<void (*)()>(&fdi_frm_fuzzify),
                                     reinterpret_cast<void (*)()>(&fdi_live_run),
                                     reinterpret_cast<void (*)()>(&fdi_plant_get_stats),
                                     reinterpret_cast<void (*)()>(&fdi_rng_seed),
                                     reinterpret_cast<void (*)()>(&fdi_sim_add_types)};

int main() {
  for (auto f : declared)
    if (!f) return 1;
  // u = 1 into K / (T s + 1), K = 2, T = 5 s: y(t) = 2 (1 - e^(-t / 5)); after 100 scans of
  // 0.1 s the output read is the last scan's, at t = 9.9 s
  const char *cfg = "base_tick = 0.1;\n"
                    "blocks = ( { name = \"u\"; type = \"constant\"; value = 1.0; },\n"
                    "  { name = \"p\"; type = \"plant.first_order\"; K = 2.0; T = 5.0;\n"
                    "    rtol = 1e-10; atol = 1e-12; } );\n"
                    "connections = [ \"u.OUT -> p.U\" ];\n";
  fdi_load_options opt = {};
  opt.add_types = fdi_sim_add_types;
  char err[FDI_ERR_LEN];
  fdi_engine *e = fdi_engine_load_string(cfg, "cpp.cfg", &opt, err, sizeof err);
  if (!e) {
    std::fprintf(stderr, "test_cpp_host: %s\n", err);
    return 1;
  }
  fdi_ref y;
  if (fdi_engine_find(e, "p.Y", &y) != FDI_OK || fdi_engine_run(e, 100, 0.0) != FDI_OK) {
    std::fprintf(stderr, "test_cpp_host: %s\n", fdi_engine_error(e));
    fdi_engine_free(e);
    return 1;
  }
  double t = fdi_engine_time(e) - fdi_engine_base_tick(e);
  double got = fdi_engine_read(e, y).v, want = 2.0 * (1.0 - std::exp(-t / 5.0));
  fdi_engine_free(e);
  char a[32], b[32];
  std::printf("test_cpp_host: y(9.9 s) = %s, closed form %s\n", fdi_shortest(a, got),
              fdi_shortest(b, want));
  fdi_rng r;
  fdi_rng_seed(&r, 1);
  double u = fdi_rng_uniform(&r);
  if (!(std::fabs(got - want) < 1e-6) || !(u > 0.0 && u <= 1.0)) {
    std::fprintf(stderr, "test_cpp_host: FAILED (y %.17g, want %.17g)\n", got, want);
    return 1;
  }
  std::printf("test_cpp_host: passed\n");
  return 0;
}
