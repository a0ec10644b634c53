/* fuzz_wire.c - libFuzzer entry for the LCM vector-message decoder (make fuzz). */
#include "targets.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) { return fdi_fuzz_wire(data, size); }
