/* targets.h - the fuzz targets (targets.c): each takes any bytes and must neither crash nor
 * leak nor trip a sanitizer. libFuzzer drives them in `make fuzz` (fuzz_*.c); the regression
 * test tests/test_fuzz_replay.c replays the corpus under tests/fuzz/ in `make test`. */
#ifndef FDI_FUZZ_TARGETS_H
#define FDI_FUZZ_TARGETS_H

#include <stddef.h>
#include <stdint.h>

/* The bytes as a config file's text: loaded, and when it loads, checked and run a few ticks. */
int fdi_fuzz_config(const uint8_t *data, size_t size);

/* The bytes as an LCM datagram on every channel the project receives (wire.c): signals_t and
 * commands_t (the vector channels), alarm_command_t (operators') and alarm_t (fdi alarm list),
 * each decoded and, when it decodes, its tag checked and its counter judged (auth.c). */
int fdi_fuzz_wire(const uint8_t *data, size_t size);

#endif
