/*
 * fdi/sim.h - the plant models of libfdi-sim (SUNDIALS CVODE): the three-tank benchmark, a
 * first-order process with dead time, the jacketed reactor, the vehicle's lateral dynamics and
 * the diesel air path (docs/plants.md). The core library (libfdi) knows the function blocks only;
 * a host that runs plants links `pkg-config --libs fdi-sim` and adds them to the registry a
 * config is loaded with: fdi_load_options.add_types = fdi_sim_add_types (or
 * fdi_sim_add_types(reg) on a registry of its own), after which `plant.*` types load like any
 * other.
 */
#ifndef FDI_SIM_H
#define FDI_SIM_H

#include "export.h"

#include "fdi.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Adds the plant types to reg. FDI_OK, or the registry's refusal (a name already there). */
FDI_API fdi_status fdi_sim_add_types(fdi_registry *reg);

#ifdef __cplusplus
}
#endif
#endif
