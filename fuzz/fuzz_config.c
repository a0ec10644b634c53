/* fuzz_config.c - libFuzzer entry for the config loader (make fuzz). */
#include "targets.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) { return fdi_fuzz_config(data, size); }
