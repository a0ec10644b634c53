/* sim_types.c - the explicit list of plant block types, and fdi_sim_init, which makes them the
 * default types of every registry (libfdi-sim on top of libfdi). */
#include "fdi/sim.h"
#include "sim_types.h"

const fdi_block_type *const fdi_sim_types[] = {
    &fdi_type_plant_three_tank,      &fdi_type_plant_first_order, &fdi_type_plant_jacket_reactor,
    &fdi_type_plant_vehicle_lateral, &fdi_type_plant_diesel_air,
};

const int fdi_sim_count = FDI_COUNT(fdi_sim_types);

void fdi_sim_init(void) { (void)fdi_default_types_add(fdi_sim_types, fdi_sim_count); }
