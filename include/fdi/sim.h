/*
 * fdi/sim.h - the plant models of libfdi-sim (SUNDIALS CVODE): the three-tank benchmark, a
 * first-order process with dead time, the jacketed reactor, the vehicle's lateral dynamics and
 * the diesel air path (docs/plants.md). The core library (libfdi) knows the function blocks only;
 * a host that runs plants links `pkg-config --libs fdi-sim` and calls fdi_sim_init() once before
 * loading a config, after which `plant.*` types load like any other.
 */
#ifndef FDI_SIM_H
#define FDI_SIM_H

#include "fdi.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Makes the plant types known to every registry made afterwards (fdi_default_types_add). */
void fdi_sim_init(void);

#ifdef __cplusplus
}
#endif
#endif
